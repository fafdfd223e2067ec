//! Procedural objects (filled in by a helper).
