//! The study zone's ground: base heightfield, craters, rocks, rocky patches,
//! a loaded DEM, and the crude map handed to the rovers at landing.
