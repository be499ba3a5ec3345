//! Planar shapes of the payload's contact face.
