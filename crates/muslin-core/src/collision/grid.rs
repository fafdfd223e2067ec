//! The paper's uniform grid over an object's bounding box (method.md,
//! "Finding collisions"): `Nx × Ny × Nz` equal cells, each with the list of
//! faces that overlap it, stored as one compressed array (cell starts +
//! face indices) so a cell's faces are contiguous in memory.

use super::query::{intersect_triangle_aabb, PackedFace};
use crate::mesh::Aabb;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How many cells along each axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum GridSpec {
    /// Chosen from the face sizes and the per-step travel ([`auto_dims`]).
    #[default]
    Auto,
    /// Given, e.g. to reproduce the paper's table: `[Nx, Ny, Nz]`.
    Fixed([usize; 3]),
}

/// Most cells a grid may have, whatever was asked: beyond this the cell
/// start array alone outgrows the object (4 bytes a cell).
pub const MAX_CELLS: usize = 64 << 20;

#[derive(Clone, Debug)]
pub struct UniformGrid {
    /// The box the grid divides [m] (the object's box grown by the margin).
    pub bounds: Aabb,
    pub dims: [usize; 3],
    /// Cells per metre along each axis: `N / (max − min)`.
    inv_cell: DVec3,
    /// `starts[n]..starts[n + 1]` indexes `faces` for cell `n`.
    starts: Vec<u32>,
    faces: Vec<u32>,
}

/// The automatic grid: cells about twice the mean face extent, never smaller
/// than the distance a particle travels in one step (`travel` [m]), and no
/// more cells than 8 per face (finer grids only add empty cells to walk).
pub fn auto_dims(bounds: &Aabb, faces: &[PackedFace], travel: f64) -> [usize; 3] {
    let size = bounds.size().max(DVec3::splat(1e-9));
    let mean_extent = if faces.is_empty() {
        size.max_element()
    } else {
        faces
            .iter()
            .map(|f| f.aabb().size().max_element())
            .sum::<f64>()
            / faces.len() as f64
    };
    let mut cell = (2.0 * mean_extent).max(travel).max(1e-6);
    let max_cells = (8 * faces.len()).clamp(1, MAX_CELLS) as f64;
    loop {
        let n = (size / cell).ceil().max(DVec3::ONE);
        if n.x * n.y * n.z <= max_cells {
            return [n.x as usize, n.y as usize, n.z as usize];
        }
        cell *= 1.1;
    }
}

impl UniformGrid {
    /// Builds the grid: a face goes in every cell its triangle overlaps once
    /// the cell is grown by `margin` [m] (the fabric thickness), so a particle
    /// within the thickness of a face finds it from its own cell.
    pub fn build(bounds: Aabb, dims: [usize; 3], faces: &[PackedFace], margin: f64) -> UniformGrid {
        let dims = dims.map(|d| d.max(1));
        let size = bounds.size().max(DVec3::splat(1e-12));
        let inv_cell = DVec3::new(dims[0] as f64, dims[1] as f64, dims[2] as f64) / size;
        let mut grid = UniformGrid {
            bounds,
            dims,
            inv_cell,
            starts: Vec::new(),
            faces: Vec::new(),
        };
        let cell_size = size / DVec3::new(dims[0] as f64, dims[1] as f64, dims[2] as f64);
        // Cells of each face, found in parallel, then counted and filled in
        // face order: the result does not depend on the thread count.
        let per_face: Vec<Vec<u32>> = faces
            .par_iter()
            .map(|f| {
                let tri = f.vertices();
                let (lo, hi) = grid.cell_range(&f.aabb().inflated(margin));
                let mut cells = Vec::new();
                for x in lo[0]..=hi[0] {
                    for y in lo[1]..=hi[1] {
                        for z in lo[2]..=hi[2] {
                            let min =
                                bounds.min + DVec3::new(x as f64, y as f64, z as f64) * cell_size;
                            let cell = Aabb {
                                min,
                                max: min + cell_size,
                            }
                            .inflated(margin);
                            if intersect_triangle_aabb(tri, &cell) {
                                cells.push(grid.linear([x, y, z]) as u32);
                            }
                        }
                    }
                }
                cells
            })
            .collect();
        let n_cells = dims[0] * dims[1] * dims[2];
        let mut counts = vec![0u32; n_cells + 1];
        for cells in &per_face {
            for &c in cells {
                counts[c as usize + 1] += 1;
            }
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let mut fill = counts.clone();
        let mut list = vec![0u32; counts[n_cells] as usize];
        for (f, cells) in per_face.iter().enumerate() {
            for &c in cells {
                list[fill[c as usize] as usize] = f as u32;
                fill[c as usize] += 1;
            }
        }
        grid.starts = counts;
        grid.faces = list;
        grid
    }

    /// The paper's linear index `n = (n_x N_y + n_y) N_z + n_z`.
    #[inline]
    pub fn linear(&self, c: [usize; 3]) -> usize {
        (c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]
    }

    /// The cell holding `p`, clamped to the grid:
    /// `n_x = floor((x − x_min) / (x_max − x_min) × N_x)`.
    #[inline]
    pub fn cell_of(&self, p: DVec3) -> [usize; 3] {
        let f = (p - self.bounds.min) * self.inv_cell;
        [
            (f.x.max(0.0) as usize).min(self.dims[0] - 1),
            (f.y.max(0.0) as usize).min(self.dims[1] - 1),
            (f.z.max(0.0) as usize).min(self.dims[2] - 1),
        ]
    }

    /// The inclusive range of cells a box overlaps.
    #[inline]
    pub fn cell_range(&self, b: &Aabb) -> ([usize; 3], [usize; 3]) {
        (self.cell_of(b.min), self.cell_of(b.max))
    }

    /// The faces listed in cell `n`.
    #[inline]
    pub fn faces_in(&self, n: usize) -> &[u32] {
        &self.faces[self.starts[n] as usize..self.starts[n + 1] as usize]
    }

    pub fn cell_count(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Face references over all cells (a face in k cells counts k times).
    pub fn entry_count(&self) -> usize {
        self.faces.len()
    }

    /// Bytes held by the grid's arrays.
    pub fn memory_bytes(&self) -> usize {
        4 * (self.starts.len() + self.faces.len())
    }

    /// Distance from `p` (inside box `b`) to the boundary of the block of
    /// cells `b` overlaps, sides on the grid's own boundary excepted (no face
    /// lies beyond those): a face listed in none of those cells is at least
    /// this far from `p`.
    pub fn distance_to_region_boundary(&self, b: &Aabb, p: DVec3) -> f64 {
        let (lo, hi) = self.cell_range(b);
        let size = DVec3::new(
            1.0 / self.inv_cell.x,
            1.0 / self.inv_cell.y,
            1.0 / self.inv_cell.z,
        );
        let mut gap = f64::INFINITY;
        for k in 0..3 {
            if lo[k] > 0 {
                gap = gap.min(p[k] - (self.bounds.min[k] + lo[k] as f64 * size[k]));
            }
            if hi[k] + 1 < self.dims[k] {
                gap = gap.min(self.bounds.min[k] + (hi[k] + 1) as f64 * size[k] - p[k]);
            }
        }
        gap.max(0.0)
    }

    /// Walks the cells the segment from `origin` along the unit `dir` to
    /// `reach` [m] passes through, in order (Amanatides & Woo's traversal),
    /// calling `visit` with each cell's faces and the distance along the ray
    /// at which it leaves the cell; stops when `visit` returns true.
    pub fn walk_ray(
        &self,
        origin: DVec3,
        dir: DVec3,
        reach: f64,
        mut visit: impl FnMut(&[u32], f64) -> bool,
    ) {
        // The part of the segment inside the grid's box (slabs).
        let (mut t0, mut t1) = (0.0_f64, reach);
        for k in 0..3 {
            if dir[k] == 0.0 {
                if origin[k] < self.bounds.min[k] || origin[k] > self.bounds.max[k] {
                    return;
                }
                continue;
            }
            let a = (self.bounds.min[k] - origin[k]) / dir[k];
            let b = (self.bounds.max[k] - origin[k]) / dir[k];
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        if t0 > t1 {
            return;
        }
        let mut cell = self.cell_of(origin + dir * t0);
        let mut next = [f64::INFINITY; 3];
        let mut delta = [f64::INFINITY; 3];
        for k in 0..3 {
            if dir[k] != 0.0 {
                let size = 1.0 / self.inv_cell[k];
                let side = cell[k] + usize::from(dir[k] > 0.0);
                next[k] = (self.bounds.min[k] + side as f64 * size - origin[k]) / dir[k];
                delta[k] = size / dir[k].abs();
            }
        }
        loop {
            let axis = (0..3)
                .min_by(|&a, &b| next[a].total_cmp(&next[b]))
                .expect("three axes");
            let exit = next[axis].min(t1);
            if visit(self.faces_in(self.linear(cell)), exit) || exit >= t1 {
                return;
            }
            if dir[axis] > 0.0 {
                if cell[axis] + 1 >= self.dims[axis] {
                    return;
                }
                cell[axis] += 1;
            } else {
                if cell[axis] == 0 {
                    return;
                }
                cell[axis] -= 1;
            }
            next[axis] += delta[axis];
        }
    }

    /// Calls `f` with every face listed in the cells that `b` overlaps (a face
    /// may come more than once when it spans several of them).
    #[inline]
    pub fn for_each_face_near(&self, b: &Aabb, mut f: impl FnMut(u32)) {
        if !self.bounds.overlaps(b) {
            return;
        }
        let (lo, hi) = self.cell_range(b);
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                let row = (x * self.dims[1] + y) * self.dims[2];
                let (s, e) = (self.starts[row + lo[2]], self.starts[row + hi[2] + 1]);
                for &face in &self.faces[s as usize..e as usize] {
                    f(face);
                }
            }
        }
    }
}
