//! Coordinate Change Dynamic Movement Primitives. (Being written.)
