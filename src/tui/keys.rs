//! The key table: every binding once, with its screens and its help text. Dispatch, the help
//! bar and the `?` list are all read from [`BINDINGS`], so they cannot disagree.

use super::app::Screen;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// What a key does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Leave the workstation.
    Quit,
    /// Show a screen.
    Show(Screen),
    /// Next / previous screen.
    CycleScreen(i8),
    /// Toggle the full key list.
    Help,
    /// Cancel running jobs (or close the key list).
    Cancel,
    /// Write the database and the normalized models.
    Save,
    /// Export the body.
    Export,
    /// Orbit the camera (yaw, pitch steps).
    Orbit(i8, i8),
    /// Pan the camera (right, up steps).
    Pan(i8, i8),
    /// Zoom in (> 1) or out.
    Zoom(f64),
    /// Back to the fitted front view.
    ResetView,
    /// Move the slider selection.
    SelectSlider(i32),
    /// Move the selected slider by this many steps.
    Adjust(f64),
    /// Pin or unpin the selected measurement.
    Pin,
    /// Wireframe on or off.
    Wireframe,
    /// Landmark markers on or off.
    Landmarks,
    /// Contours on or off.
    Contours,
    /// Clay or the base-colour texture.
    Flat,
    /// Play or stop the walk clip.
    Play,
    /// What the preview shows: body, example, example vs fit, reference.
    CycleSource,
    /// Select another example.
    SelectExample(i32),
    /// Select another landmark of the example shown (the landmark editor).
    SelectMark(i32),
    /// The mean body.
    ResetBody,
    /// A random body.
    Random,
    /// Queue the body for the batch.
    SendToBatch,
    /// Undo the last body change.
    Undo,
    /// Normalize the selected example.
    NormalizeOne,
    /// Normalize every example.
    NormalizeAll,
    /// Analyze (PCA) with the current selection rule.
    Analyze,
    /// Move the selection rule's value: steps towards more components (negative: fewer).
    Selection(i32),
    /// Switch the selection rule's kind (per-vertex std, energy, standardized, count).
    RuleKind,
    /// Run the GA for the selected measurement from the selected example.
    Ga,
    /// Relearn the constrained mapping.
    MapConstrained,
    /// Write the batch.
    Batch,
    /// Another plot (when one shows at a time).
    CyclePlot(i32),
}

/// One binding.
#[derive(Debug, Clone, Copy)]
pub struct Binding {
    /// The key.
    pub code: KeyCode,
    /// Needs Ctrl.
    pub ctrl: bool,
    /// Screens where it works (empty: every screen, the console included).
    pub screens: &'static [Screen],
    /// What it does.
    pub action: Action,
    /// How the key is written in the help (bindings sharing a label are listed once).
    pub label: &'static str,
    /// What it does, in a few words.
    pub help: &'static str,
    /// Shown in the one-line help bar.
    pub bar: bool,
}

use Action as A;
use KeyCode as K;
use Screen as S;

const NOT_CONSOLE: &[Screen] = &[S::Pipeline, S::Preview, S::Plots];
const PIPE: &[Screen] = &[S::Pipeline];
const PREV: &[Screen] = &[S::Preview];
const PLOTS: &[Screen] = &[S::Plots];
const PIPE_PLOTS: &[Screen] = &[S::Pipeline, S::Plots];
const ALL: &[Screen] = &[];

const fn b(
    code: KeyCode,
    screens: &'static [Screen],
    action: Action,
    label: &'static str,
    help: &'static str,
    bar: bool,
) -> Binding {
    Binding {
        code,
        ctrl: false,
        screens,
        action,
        label,
        help,
        bar,
    }
}

/// Every key binding.
pub const BINDINGS: &[Binding] = &[
    Binding {
        ctrl: true,
        ..b(K::Char('c'), ALL, A::Quit, "^C", "quit", false)
    },
    b(K::Char('q'), NOT_CONSOLE, A::Quit, "q", "quit", true),
    b(K::Char('?'), NOT_CONSOLE, A::Help, "?", "all keys", true),
    b(
        K::F(1),
        ALL,
        A::Show(S::Pipeline),
        "1-4 F1-F4",
        "screens",
        true,
    ),
    b(
        K::F(2),
        ALL,
        A::Show(S::Preview),
        "1-4 F1-F4",
        "screens",
        false,
    ),
    b(
        K::F(3),
        ALL,
        A::Show(S::Plots),
        "1-4 F1-F4",
        "screens",
        false,
    ),
    b(
        K::F(4),
        ALL,
        A::Show(S::Console),
        "1-4 F1-F4",
        "screens",
        false,
    ),
    b(
        K::Char('1'),
        NOT_CONSOLE,
        A::Show(S::Pipeline),
        "1-4 F1-F4",
        "screens",
        false,
    ),
    b(
        K::Char('2'),
        NOT_CONSOLE,
        A::Show(S::Preview),
        "1-4 F1-F4",
        "screens",
        false,
    ),
    b(
        K::Char('3'),
        NOT_CONSOLE,
        A::Show(S::Plots),
        "1-4 F1-F4",
        "screens",
        false,
    ),
    b(
        K::Char('4'),
        NOT_CONSOLE,
        A::Show(S::Console),
        "1-4 F1-F4",
        "screens",
        false,
    ),
    b(
        K::Char(':'),
        NOT_CONSOLE,
        A::Show(S::Console),
        ":",
        "console",
        false,
    ),
    b(K::Tab, ALL, A::CycleScreen(1), "Tab", "next screen", false),
    b(
        K::BackTab,
        ALL,
        A::CycleScreen(-1),
        "Tab",
        "next screen",
        false,
    ),
    b(K::Esc, ALL, A::Cancel, "Esc", "cancel jobs", true),
    b(K::Char('s'), NOT_CONSOLE, A::Save, "s", "save", true),
    b(
        K::Char('e'),
        NOT_CONSOLE,
        A::Export,
        "e",
        "export body",
        true,
    ),
    // Pipeline
    b(
        K::Up,
        PIPE,
        A::SelectExample(-1),
        "↑↓ jk",
        "select example",
        true,
    ),
    b(
        K::Down,
        PIPE,
        A::SelectExample(1),
        "↑↓ jk",
        "select example",
        false,
    ),
    b(
        K::Char('k'),
        PIPE,
        A::SelectExample(-1),
        "↑↓ jk",
        "select example",
        false,
    ),
    b(
        K::Char('j'),
        PIPE,
        A::SelectExample(1),
        "↑↓ jk",
        "select example",
        false,
    ),
    b(
        K::Char('n'),
        PIPE,
        A::NormalizeOne,
        "n",
        "normalize it",
        true,
    ),
    b(
        K::Char('N'),
        PIPE,
        A::NormalizeAll,
        "N",
        "normalize all",
        true,
    ),
    b(K::Char('a'), PIPE_PLOTS, A::Analyze, "a", "analyze", true),
    b(
        K::Char('t'),
        PIPE_PLOTS,
        A::RuleKind,
        "t",
        "selection rule",
        true,
    ),
    b(
        K::Char('+'),
        PIPE_PLOTS,
        A::Selection(1),
        "+/-",
        "keep more/fewer",
        true,
    ),
    b(
        K::Char('='),
        PIPE_PLOTS,
        A::Selection(1),
        "+/-",
        "keep more/fewer",
        false,
    ),
    b(
        K::Char('-'),
        PIPE_PLOTS,
        A::Selection(-1),
        "+/-",
        "keep more/fewer",
        false,
    ),
    b(
        K::Char('g'),
        PIPE,
        A::Ga,
        "g",
        "GA (selected measurement)",
        true,
    ),
    b(
        K::Char('M'),
        PIPE,
        A::MapConstrained,
        "M",
        "relearn mapping",
        false,
    ),
    b(K::Char('B'), PIPE, A::Batch, "B", "write batch", false),
    // Preview
    b(
        K::Left,
        PREV,
        A::Orbit(-1, 0),
        "←→↑↓",
        "orbit (or drag)",
        true,
    ),
    b(
        K::Right,
        PREV,
        A::Orbit(1, 0),
        "←→↑↓",
        "orbit (or drag)",
        false,
    ),
    b(
        K::Up,
        PREV,
        A::Orbit(0, 1),
        "←→↑↓",
        "orbit (or drag)",
        false,
    ),
    b(
        K::Down,
        PREV,
        A::Orbit(0, -1),
        "←→↑↓",
        "orbit (or drag)",
        false,
    ),
    b(
        K::Char('z'),
        PREV,
        A::Zoom(1.25),
        "z/Z",
        "zoom (or wheel)",
        false,
    ),
    b(
        K::Char('Z'),
        PREV,
        A::Zoom(0.8),
        "z/Z",
        "zoom (or wheel)",
        false,
    ),
    b(K::Char('W'), PREV, A::Pan(0, 1), "WASD", "pan", false),
    b(K::Char('S'), PREV, A::Pan(0, -1), "WASD", "pan", false),
    b(K::Char('A'), PREV, A::Pan(-1, 0), "WASD", "pan", false),
    b(K::Char('D'), PREV, A::Pan(1, 0), "WASD", "pan", false),
    b(K::Char('o'), PREV, A::ResetView, "o", "reset view", false),
    b(
        K::Char('j'),
        PREV,
        A::SelectSlider(1),
        "jk",
        "select slider",
        true,
    ),
    b(
        K::Char('k'),
        PREV,
        A::SelectSlider(-1),
        "jk",
        "select slider",
        false,
    ),
    b(
        K::PageDown,
        PREV,
        A::SelectSlider(10),
        "PgUp/PgDn",
        "slider page",
        false,
    ),
    b(
        K::PageUp,
        PREV,
        A::SelectSlider(-10),
        "PgUp/PgDn",
        "slider page",
        false,
    ),
    b(
        K::Char('l'),
        PREV,
        A::Adjust(1.0),
        "hl HL",
        "move slider (x5)",
        true,
    ),
    b(
        K::Char('h'),
        PREV,
        A::Adjust(-1.0),
        "hl HL",
        "move slider (x5)",
        false,
    ),
    b(
        K::Char('L'),
        PREV,
        A::Adjust(5.0),
        "hl HL",
        "move slider (x5)",
        false,
    ),
    b(
        K::Char('H'),
        PREV,
        A::Adjust(-5.0),
        "hl HL",
        "move slider (x5)",
        false,
    ),
    b(K::Char('p'), PREV, A::Pin, "p", "pin", true),
    b(K::Char('w'), PREV, A::Wireframe, "w", "wireframe", false),
    b(K::Char('m'), PREV, A::Landmarks, "m", "landmarks", false),
    b(K::Char('c'), PREV, A::Contours, "c", "contours", false),
    b(
        K::Char('f'),
        PREV,
        A::Flat,
        "f",
        "flat (clay) / textured",
        false,
    ),
    b(K::Char(' '), PREV, A::Play, "Space", "play walk", false),
    b(
        K::Char('v'),
        PREV,
        A::CycleSource,
        "v",
        "body/example/fit",
        true,
    ),
    b(
        K::Char('['),
        PREV,
        A::SelectExample(-1),
        "[ ]",
        "example",
        false,
    ),
    b(
        K::Char(']'),
        PREV,
        A::SelectExample(1),
        "[ ]",
        "example",
        false,
    ),
    b(
        K::Char(','),
        PREV,
        A::SelectMark(-1),
        ", .",
        "landmark (right-click moves it)",
        false,
    ),
    b(
        K::Char('.'),
        PREV,
        A::SelectMark(1),
        ", .",
        "landmark (right-click moves it)",
        false,
    ),
    b(K::Char('r'), PREV, A::ResetBody, "r", "reset", true),
    b(K::Char('d'), PREV, A::Random, "d", "random", true),
    b(K::Char('b'), PREV, A::SendToBatch, "b", "to batch", true),
    b(K::Char('u'), PREV, A::Undo, "u", "undo", false),
    // Plots
    b(K::Right, PLOTS, A::CyclePlot(1), "←→", "next plot", true),
    b(K::Left, PLOTS, A::CyclePlot(-1), "←→", "next plot", false),
];

/// The action of key `k` on `screen`.
pub fn action(screen: Screen, k: &KeyEvent) -> Option<Action> {
    let ctrl = k.modifiers.contains(KeyModifiers::CONTROL);
    BINDINGS
        .iter()
        .find(|b| {
            b.code == k.code
                && b.ctrl == ctrl
                && (b.screens.is_empty() || b.screens.contains(&screen))
        })
        .map(|b| b.action)
}

/// Bindings of `screen` (and global ones), one per label, in table order.
pub fn listed(screen: Screen, bar_only: bool) -> Vec<&'static Binding> {
    let mut seen: Vec<&str> = Vec::new();
    let mut out = Vec::new();
    for b in BINDINGS {
        let here = b.screens.is_empty() || b.screens.contains(&screen);
        if !here || (bar_only && !b.bar) || seen.contains(&b.label) {
            continue;
        }
        seen.push(b.label);
        out.push(b);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_key_means_two_things_on_one_screen() {
        for s in [S::Pipeline, S::Preview, S::Plots, S::Console] {
            for (i, a) in BINDINGS.iter().enumerate() {
                for b2 in &BINDINGS[i + 1..] {
                    let both = |x: &Binding| x.screens.is_empty() || x.screens.contains(&s);
                    assert!(
                        !(a.code == b2.code && a.ctrl == b2.ctrl && both(a) && both(b2)),
                        "{:?} is bound twice on {s:?}",
                        a.code
                    );
                }
            }
        }
    }

    #[test]
    fn the_console_keeps_printable_keys_for_typing() {
        for b in BINDINGS {
            if let K::Char(_) = b.code
                && !b.ctrl
            {
                assert!(!b.screens.is_empty(), "{:?} would eat typing", b.code);
                assert!(!b.screens.contains(&S::Console));
            }
        }
        let k = KeyEvent::new(K::Char('q'), KeyModifiers::NONE);
        assert_eq!(action(S::Console, &k), None);
        assert_eq!(action(S::Pipeline, &k), Some(A::Quit));
    }
}
