//! A picture of the robot without OpenGL: the simulator's capsules and spheres seen through a
//! perspective camera that tracks the pelvis, drawn with plotters into an animated GIF, over a
//! 0.5 m floor grid so motion shows.

use std::path::Path;

use ilc_sim::{Shape, ShapeKind};
use plotters::prelude::*;

/// Image size (pixels).
const SIZE: (u32, u32) = (480, 360);
/// Camera offset from the pelvis (m): front-left, slightly above, looking at the pelvis.
const CAMERA_OFFSET: [f64; 3] = [1.6, -2.4, 0.5];
/// Focal length (pixels).
const FOCAL: f64 = 420.0;

struct Camera {
    eye: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    forward: [f64; 3],
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt().max(1e-12);
    [a[0] / n, a[1] / n, a[2] / n]
}

impl Camera {
    fn tracking(target: [f64; 3]) -> Self {
        let eye = [
            target[0] + CAMERA_OFFSET[0],
            target[1] + CAMERA_OFFSET[1],
            target[2] + CAMERA_OFFSET[2],
        ];
        let look = [target[0], target[1], target[2] - 0.3];
        let forward = unit(sub(look, eye));
        let right = unit(cross(forward, [0.0, 0.0, 1.0]));
        let up = cross(right, forward);
        Self {
            eye,
            right,
            up,
            forward,
        }
    }

    /// Pixel position and depth of a world point, `None` behind the camera.
    fn project(&self, p: [f64; 3]) -> Option<((i32, i32), f64)> {
        let d = sub(p, self.eye);
        let z = dot(d, self.forward);
        if z < 0.1 {
            return None;
        }
        let x = SIZE.0 as f64 / 2.0 + FOCAL * dot(d, self.right) / z;
        let y = SIZE.1 as f64 / 2.0 - FOCAL * dot(d, self.up) / z;
        Some(((x as i32, y as i32), z))
    }
}

fn colour(rgba: [f32; 4]) -> RGBColor {
    RGBColor(
        (rgba[0] * 255.0) as u8,
        (rgba[1] * 255.0) as u8,
        (rgba[2] * 255.0) as u8,
    )
}

/// Draws one frame: floor grid around the pelvis, then the shapes far to near.
fn draw_frame<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    shapes: &[Shape],
    pelvis: [f64; 3],
    caption: &str,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{e}");
    area.fill(&RGBColor(235, 240, 245)).map_err(err)?;
    let camera = Camera::tracking(pelvis);
    let grid = 0.5;
    let (cx, cy) = (
        (pelvis[0] / grid).round() * grid,
        (pelvis[1] / grid).round() * grid,
    );
    for k in -5..=5 {
        let offset = k as f64 * grid;
        for (a, b) in [
            ([cx + offset, cy - 4.0, 0.0], [cx + offset, cy + 4.0, 0.0]),
            ([cx - 4.0, cy + offset, 0.0], [cx + 4.0, cy + offset, 0.0]),
        ] {
            // Lines that pass close to the camera would project across the whole image.
            if let (Some((pa, za)), Some((pb, zb))) = (camera.project(a), camera.project(b))
                && za > 1.0
                && zb > 1.0
            {
                area.draw(&PathElement::new(
                    vec![pa, pb],
                    RGBColor(190, 195, 200).stroke_width(1),
                ))
                .map_err(err)?;
            }
        }
    }
    let mut drawable: Vec<(f64, &Shape)> = shapes
        .iter()
        .map(|s| {
            let centre = match s.kind {
                ShapeKind::Capsule { from, to } => [
                    (from[0] + to[0]) / 2.0,
                    (from[1] + to[1]) / 2.0,
                    (from[2] + to[2]) / 2.0,
                ],
                ShapeKind::Sphere { centre } => centre,
            };
            (dot(sub(centre, camera.eye), camera.forward), s)
        })
        .collect();
    drawable.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, shape) in drawable {
        let c = colour(shape.rgba);
        match shape.kind {
            ShapeKind::Capsule { from, to } => {
                if let (Some((a, za)), Some((b, zb))) = (camera.project(from), camera.project(to)) {
                    let width = (2.0 * shape.radius * FOCAL / ((za + zb) / 2.0)).max(1.0) as u32;
                    area.draw(&PathElement::new(vec![a, b], c.stroke_width(width)))
                        .map_err(err)?;
                    for (p, z) in [(a, za), (b, zb)] {
                        area.draw(&Circle::new(
                            p,
                            (shape.radius * FOCAL / z).max(0.5) as i32,
                            c.filled(),
                        ))
                        .map_err(err)?;
                    }
                }
            }
            ShapeKind::Sphere { centre } => {
                if let Some((p, z)) = camera.project(centre) {
                    area.draw(&Circle::new(
                        p,
                        (shape.radius * FOCAL / z).max(1.0) as i32,
                        c.filled(),
                    ))
                    .map_err(err)?;
                }
            }
        }
    }
    area.draw(&Text::new(
        caption.to_string(),
        (8, 8),
        ("sans-serif", 16).into_font(),
    ))
    .map_err(err)?;
    area.present().map_err(err)?;
    Ok(())
}

/// Writes an animated GIF of `frames` (shapes, pelvis position, caption), `frame_ms` apart.
///
/// # Errors
/// Drawing or file errors.
pub fn write_gif(
    path: &Path,
    frames: &[(Vec<Shape>, [f64; 3], String)],
    frame_ms: u32,
) -> anyhow::Result<()> {
    let root = BitMapBackend::gif(path, SIZE, frame_ms)?.into_drawing_area();
    for (shapes, pelvis, caption) in frames {
        draw_frame(&root, shapes, *pelvis, caption)?;
    }
    Ok(())
}

/// Writes one frame as a PNG.
///
/// # Errors
/// Drawing or file errors.
pub fn write_png(
    path: &Path,
    shapes: &[Shape],
    pelvis: [f64; 3],
    caption: &str,
) -> anyhow::Result<()> {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    draw_frame(&root, shapes, pelvis, caption)
}
