//! The landmark editor on the preview (issue 12). With the preview on an example (`v`), `,`
//! and `.` select one of its landmarks (drawn highlighted, with its name), and a right click
//! moves it to the vertex under the mouse. The console's `lm` commands rename, add, delete,
//! place automatically and save; `normalize NAME` then fits with the corrected landmarks.

use super::app::App;
use super::preview::Source;
use crate::bvh::Bvh;
use crate::command::{Command, LandmarkEdit, Spot};
use crate::geom::Real;
use crate::landmarks::Landmarks;
use crate::landmarks::auto::edit::pick_vertex;
use crate::model::Model;
use crate::render::Camera;
use ratatui::buffer::Buffer;
use ratatui::layout::{Position, Rect};
use std::sync::Arc;

impl App {
    /// Quits, unless landmark edits are unsaved and this is the first time of asking: then it
    /// says which and how to save them, and the next quit goes.
    pub(super) fn quit_unless_unsaved(&mut self) {
        let unsaved = self.session.unsaved_landmarks();
        let asked = matches!(&self.status, Some((true, t)) if t.starts_with(UNSAVED));
        if unsaved.is_empty() || asked {
            self.quit = true;
            return;
        }
        let first = unsaved[0].to_string();
        self.status = Some((
            true,
            format!(
                "{UNSAVED} {}: `:lm {first} save`, or quit again to drop them",
                unsaved.join(", ")
            ),
        ));
    }

    /// The example the preview shows, when it shows one as loaded.
    fn shown_example(&self) -> Option<(&str, &Arc<Model>)> {
        if self.source != Source::Example {
            return None;
        }
        let e = self.session.examples().get(self.example)?;
        Some((e.name.as_str(), e.model.as_ref()?))
    }

    fn marks(&self) -> Option<&Landmarks> {
        self.shown_example()?.1.landmarks.as_ref()
    }

    /// The selected landmark of the shown example: (name, index, count).
    pub fn mark(&self) -> Option<(String, usize, usize)> {
        let lm = self.marks()?;
        let n = lm.landmarks.len();
        let i = self.mark % n.max(1);
        lm.landmarks.keys().nth(i).map(|k| (k.clone(), i, n))
    }

    /// Selects the landmark `d` places on (the preview switches to the example, markers on).
    pub(super) fn select_mark(&mut self, d: i32) {
        self.source = Source::Example;
        self.toggles.landmarks = true;
        let n = self.marks().map_or(0, |l| l.landmarks.len());
        if n == 0 {
            let name = self.shown_example().map_or("EXAMPLE", |e| e.0).to_string();
            self.status = Some((
                true,
                format!("no landmarks on this example: place them with `:lm {name} detect`"),
            ));
            return;
        }
        self.mark = (self.mark as i64 + d as i64).rem_euclid(n as i64) as usize;
        if let Some((name, i, n)) = self.mark() {
            self.status = Some((
                false,
                format!(
                    "landmark {name} ({}/{n}): right-click the example to move it",
                    i + 1
                ),
            ));
        }
    }

    /// A right click at terminal cell (`col`, `row`): the selected landmark moves to the vertex
    /// under it.
    pub(super) fn place_mark(&mut self, col: u16, row: u16) {
        let area = self.areas.get().preview;
        if !area.contains(Position::new(col, row)) {
            return;
        }
        let (Some((example, model)), Some((name, _, _))) = (self.shown_example(), self.mark())
        else {
            return;
        };
        let Some((cam, w, h)) = self.cache.borrow().camera else {
            return;
        };
        let x = (col - area.x) as Real + 0.5;
        let y = (row - area.y) as Real + 0.5;
        let (o, d) = cam.ray(
            x * w as Real / area.width as Real,
            y * h as Real / area.height as Real,
            w,
            h,
        );
        let hit = Bvh::from_mesh(&model.mesh)
            .ok()
            .and_then(|bvh| pick_vertex(&bvh, &model.mesh, &o, &d));
        let example = example.to_string();
        match hit {
            Some(v) => self.apply(Command::Landmark {
                example,
                edit: LandmarkEdit::Set {
                    name,
                    to: Spot::Vertex(v),
                },
            }),
            None => self.status = Some((true, "no surface under the mouse".into())),
        }
    }
}

/// How the warning of unsaved landmark edits starts.
const UNSAVED: &str = "unsaved landmark edits on";

/// Draws the selected landmark over the preview's cells: a diamond and its name.
pub(super) fn overlay(app: &App, camera: &(Camera, u32, u32), area: Rect, buf: &mut Buffer) {
    if !app.toggles.landmarks {
        return;
    }
    let (Some((_, model)), Some((name, _, _))) = (app.shown_example(), app.mark()) else {
        return;
    };
    let Some(p) = model
        .landmarks
        .as_ref()
        .and_then(|l| l.landmarks.get(&name))
        .and_then(|a| a.point(&model.mesh.positions))
    else {
        return;
    };
    let (cam, w, h) = camera;
    let Some((x, y)) = cam.project(&p, *w, *h) else {
        return;
    };
    let col = (x * area.width as Real / *w as Real).floor();
    let row = (y * area.height as Real / *h as Real).floor();
    if col < 0.0 || row < 0.0 || col >= area.width as Real || row >= area.height as Real {
        return;
    }
    let (cx, cy) = (area.x + col as u16, area.y + row as u16);
    let style = app.theme.selected();
    let label = format!("◆{name}");
    for (i, ch) in label.chars().enumerate() {
        let at = cx as usize + i;
        if at >= (area.x + area.width) as usize {
            break;
        }
        if let Some(cell) = buf.cell_mut((at as u16, cy)) {
            cell.set_char(ch).set_style(style);
        }
    }
}
