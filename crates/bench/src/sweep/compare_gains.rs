//! Gain comparison across inclinations (in progress).
