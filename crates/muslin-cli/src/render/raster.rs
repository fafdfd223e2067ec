//! A small software rasterizer: perspective camera, z-buffer, flat Lambert
//! shading with a headlight, one colour per face. Enough for previews with
//! no GPU and no browser.

use super::colors::{srgb_byte, BACKGROUND};
use glam::{Mat4, Vec3, Vec4Swizzles};

/// A perspective camera looking at `target` from `eye`, +Y up.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    /// Vertical field of view [rad].
    pub fov_y: f32,
}

impl Camera {
    /// The viewer's framing: looking along `-direction` at the centre of the
    /// bounds, far enough that their bounding sphere fits.
    pub fn framing(min: Vec3, max: Vec3, direction: Vec3) -> Camera {
        let fov_y = 35f32.to_radians();
        let center = 0.5 * (min + max);
        let radius = (0.5 * (max - min).length()).max(0.05);
        let distance = radius / (0.5 * fov_y).sin() * 0.95;
        Camera {
            eye: center + direction.normalize() * distance,
            target: center,
            fov_y,
        }
    }
}

/// An RGB picture with its depth buffer.
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    /// sRGB bytes, row-major from the top, 3 per pixel.
    pub rgb: Vec<u8>,
    /// NDC depth per pixel (smaller is nearer).
    depth: Vec<f32>,
}

/// A mesh to draw: positions [m], triangles and one linear colour per face.
pub struct Mesh<'a> {
    pub positions: &'a [Vec3],
    pub triangles: &'a [[u32; 3]],
    pub face_colors: &'a [[f32; 3]],
    /// Drawn as if this much nearer the eye [m] (a polygon offset): cloth
    /// lies a thickness off the body, and its flat triangles cut the
    /// chords of a curved body by about as much, so without it the body
    /// shows through in specks.
    pub toward_eye: f32,
}

impl Canvas {
    pub fn new(width: usize, height: usize) -> Canvas {
        Canvas {
            width,
            height,
            rgb: BACKGROUND.repeat(width * height),
            depth: vec![f32::INFINITY; width * height],
        }
    }

    /// Draws `mesh` seen by `camera` (both sides of every face lit).
    pub fn draw(&mut self, camera: &Camera, mesh: &Mesh) {
        let (w, h) = (self.width as f32, self.height as f32);
        let distance = (camera.eye - camera.target).length();
        let view = Mat4::look_at_rh(camera.eye, camera.target, Vec3::Y);
        let projection =
            Mat4::perspective_rh_gl(camera.fov_y, w / h, distance / 100.0, distance * 10.0);
        let clip = projection * view;
        // Screen x, y [px] and NDC z; None behind the near plane.
        let screen: Vec<Option<Vec3>> = mesh
            .positions
            .iter()
            .map(|&p| {
                let p = p + (camera.eye - p).normalize_or_zero() * mesh.toward_eye;
                let c = clip * p.extend(1.0);
                (c.w > 1e-6).then(|| {
                    let ndc = c.xyz() / c.w;
                    Vec3::new((ndc.x + 1.0) * 0.5 * w, (1.0 - ndc.y) * 0.5 * h, ndc.z)
                })
            })
            .collect();
        // Headlight: from the camera, a little above and to the right.
        let forward = (camera.target - camera.eye).normalize();
        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
        let up = right.cross(forward);
        let light = -(forward - 0.3 * right - 0.5 * up).normalize();
        for (f, tri) in mesh.triangles.iter().enumerate() {
            let [a, b, c] = tri.map(|v| mesh.positions[v as usize]);
            let normal = (b - a).cross(c - a).normalize_or_zero();
            // Lambert, two-sided, with ambient: I = k_a + k_d |n·l|.
            let shade = 0.35 + 0.65 * normal.dot(light).abs();
            let color = mesh.face_colors[f].map(|c| srgb_byte(c * shade));
            if let [Some(p0), Some(p1), Some(p2)] = tri.map(|v| screen[v as usize]) {
                self.fill(p0, p1, p2, color);
            }
        }
    }

    /// Fills a screen triangle: pixel centres inside by edge functions, depth
    /// interpolated linearly (NDC depth is affine in screen space).
    fn fill(&mut self, p0: Vec3, p1: Vec3, p2: Vec3, color: [u8; 3]) {
        let edge =
            |a: Vec3, b: Vec3, x: f32, y: f32| (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x);
        let area = edge(p0, p1, p2.x, p2.y);
        if area.abs() < 1e-12 {
            return;
        }
        let x0 = p0.x.min(p1.x).min(p2.x).floor().max(0.0) as usize;
        let y0 = p0.y.min(p1.y).min(p2.y).floor().max(0.0) as usize;
        let x1 = (p0.x.max(p1.x).max(p2.x).ceil() as isize).min(self.width as isize - 1);
        let y1 = (p0.y.max(p1.y).max(p2.y).ceil() as isize).min(self.height as isize - 1);
        if x1 < 0 || y1 < 0 {
            return;
        }
        for y in y0..=y1 as usize {
            let py = y as f32 + 0.5;
            for x in x0..=x1 as usize {
                let px = x as f32 + 0.5;
                let w0 = edge(p1, p2, px, py) / area;
                let w1 = edge(p2, p0, px, py) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * p0.z + w1 * p1.z + w2 * p2.z;
                let i = y * self.width + x;
                if z < self.depth[i] && z >= -1.0 {
                    self.depth[i] = z;
                    self.rgb[3 * i..3 * i + 3].copy_from_slice(&color);
                }
            }
        }
    }

    /// Copies `other` into this canvas with its top-left corner at column `x`.
    pub fn blit(&mut self, other: &Canvas, x: usize) {
        for y in 0..other.height.min(self.height) {
            let n = other.width.min(self.width.saturating_sub(x));
            let dst = 3 * (y * self.width + x);
            let src = 3 * y * other.width;
            self.rgb[dst..dst + 3 * n].copy_from_slice(&other.rgb[src..src + 3 * n]);
        }
    }

    /// PNG bytes (8-bit RGB).
    pub fn to_png(&self) -> Result<Vec<u8>, png::EncodingError> {
        let mut bytes = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut bytes, self.width as u32, self.height as u32);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            encoder.set_compression(png::Compression::Fast);
            let mut writer = encoder.write_header()?;
            writer.write_image_data(&self.rgb)?;
        }
        Ok(bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearer_face_wins() {
        let positions = [
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(-1.0, -1.0, 0.5),
            Vec3::new(1.0, -1.0, 0.5),
            Vec3::new(0.0, 1.0, 0.5),
        ];
        let triangles = [[0, 1, 2], [3, 4, 5]];
        let colors = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
        let mut canvas = Canvas::new(32, 32);
        let camera = Camera::framing(Vec3::splat(-1.0), Vec3::splat(1.0), Vec3::Z);
        canvas.draw(
            &camera,
            &Mesh {
                positions: &positions,
                triangles: &triangles,
                face_colors: &colors,
                toward_eye: 0.0,
            },
        );
        let centre = 3 * (16 * 32 + 16);
        let px = &canvas.rgb[centre..centre + 3];
        assert!(
            px[2] > 150 && px[0] < 50,
            "the nearer (blue) face should cover the centre: {px:?}"
        );
    }

    #[test]
    fn an_offset_face_wins_over_one_just_in_front_of_it() {
        let (near, far) = (
            [
                Vec3::new(-1.0, -1.0, 0.01),
                Vec3::new(1.0, -1.0, 0.01),
                Vec3::new(0.0, 1.0, 0.01),
            ],
            [
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
        );
        let camera = Camera::framing(Vec3::splat(-1.0), Vec3::splat(1.0), Vec3::Z);
        let mut canvas = Canvas::new(32, 32);
        for (positions, color, toward_eye) in
            [(&near, [1.0, 0.0, 0.0], 0.0), (&far, [0.0, 0.0, 1.0], 0.02)]
        {
            canvas.draw(
                &camera,
                &Mesh {
                    positions,
                    triangles: &[[0, 1, 2]],
                    face_colors: &[color],
                    toward_eye,
                },
            );
        }
        let centre = 3 * (16 * 32 + 16);
        assert!(
            canvas.rgb[centre + 2] > 150,
            "{:?}",
            &canvas.rgb[centre..centre + 3]
        );
    }
}
