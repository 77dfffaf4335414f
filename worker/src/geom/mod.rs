//! Geometry vocabulary every other module speaks: cubic Bézier segments,
//! closed contours and outlines in canvas pixels (y down), plus the Coons
//! lattice and the glyph mesh built on them.

mod cubic;
mod fit;
pub mod intersections;
mod lattice;
mod mesh;
mod outline;

pub use cubic::Cubic;
pub use fit::{ink_box, onto_canvas};
pub use intersections::Intersections;
pub use lattice::{LATTICE_POINTS, Lattice, apply as lattice_apply};
pub use mesh::{Mesh, winding};
pub use outline::{Contour, Outline, Rect};

pub use glam::Vec2;
