//! Unit tests of the script engine.
