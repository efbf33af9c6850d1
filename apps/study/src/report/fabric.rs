//! Figure 10: the frictional contacts' fabric tensor against σ̃.

use super::*;

// ---------------------------------------------------------------- figure 10

pub(super) fn fig10_fabric(points: &[PointData], out: &Path) -> anyhow::Result<Vec<FigureEntry>> {
    let gs = main_groups(points);
    let mut anisotropy = Vec::new();
    let mut angle = Vec::new();
    for (c, (k, v)) in gs.iter().enumerate() {
        let label = group_label(k);
        let x = |p: &PointData| p.stress();
        anisotropy.push(stat_series(
            label.clone(),
            c,
            v,
            x,
            |p| {
                p.averages.get(
                    graph_persistence::Boundary::Periodic,
                    crate::network::Measure::FabricAnisotropy,
                )
            },
            false,
        ));
        angle.push(stat_series(
            label,
            c,
            v,
            x,
            |p| {
                p.averages.get(
                    graph_persistence::Boundary::Periodic,
                    crate::network::Measure::FabricAngle,
                )
            },
            false,
        ));
    }
    let measured = |s: &Vec<Series>| s.iter().any(|s| s.points.iter().any(|p| p.1.is_finite()));
    if !measured(&anisotropy) {
        anyhow::bail!("no frame with frictional contacts");
    }
    let fig = Panels {
        title: "Fabric of the frictional contacts in the flow–gradient plane".into(),
        grid: (1, 2),
        panel_size: (720, 540),
        charts: vec![
            Chart {
                title: "Anisotropy of the fabric tensor ⟨n nᵀ⟩".into(),
                x_label: "imposed stress σ̃".into(),
                y_label: "anisotropy (0 isotropic, 1 one direction; mean ± s.e.)".into(),
                log_x: true,
                series: anisotropy,
                ..Default::default()
            },
            Chart {
                title: "Principal direction (compression axis: 135°)".into(),
                x_label: "imposed stress σ̃".into(),
                y_label: "angle from the flow direction, degrees (mean ± s.e.)".into(),
                log_x: true,
                series: angle,
                y_range: Some((0.0, 180.0)),
                ..Default::default()
            },
        ],
    };
    saved(&fig, out, "fig10_fabric")?;
    let used: Vec<&PointData> = gs.iter().flat_map(|(_, v)| v.iter().copied()).collect();
    Ok(vec![entry(
        "10",
        "fig10_fabric",
        format!(
            "The paper's first claim, measured: chains along the compression axis at low stress, isotropic \
             loops at high stress. For each frame, the fabric tensor R = ⟨n nᵀ⟩ of the frictional contacts' \
             unit normals, projected on the flow (x) – gradient (y) plane: its anisotropy \
             √((Rxx − Ryy)² + 4Rxy²)/(Rxx + Ryy) (left) and the angle of its principal axis from the flow \
             direction (right; the compression axis of the shear is at 135°); mean ± standard error over the \
             frames after the transient. {}",
            provenance(&used)
        ),
    )])
}
