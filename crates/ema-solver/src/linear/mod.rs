//! Linear analysis: placeholder, being written.
