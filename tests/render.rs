//! The headless robot picture: the simulator's shapes and a rendered frame.

use ilc_sim::{CassieModel, CassieSim, RobotSim, ShapeKind, SimConfig};

#[test]
fn the_robot_renders_without_opengl() -> anyhow::Result<()> {
    let model = CassieModel::embedded()?;
    let sim = CassieSim::new(&model, SimConfig::nominal())?;
    let shapes = sim.shapes();
    let capsules = shapes
        .iter()
        .filter(|s| matches!(s.kind, ShapeKind::Capsule { .. }))
        .count();
    assert!(capsules >= 20, "legs, rods and feet: {capsules} capsules");
    let pelvis = sim.state().pelvis_position_world;
    let lowest = shapes
        .iter()
        .map(|s| match s.kind {
            ShapeKind::Capsule { from, to } => from[2].min(to[2]) - s.radius,
            ShapeKind::Sphere { centre } => centre[2] - s.radius,
        })
        .fold(f64::MAX, f64::min);
    assert!(
        lowest.abs() < 0.01,
        "the feet stand on the floor: lowest point {lowest} m"
    );
    let path = std::env::temp_dir().join(format!("ilc-frame-{}.png", std::process::id()));
    ilc::render::write_png(&path, &shapes, pelvis, "standing")?;
    assert!(std::fs::metadata(&path)?.len() > 1000);
    Ok(())
}
