//! Motion-capture sensing model.
