//! Integration tests: the library and the built binary, on fixtures and ../shared data.
