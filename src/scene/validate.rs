//! The checks of a deserialised scene, table by table: the first problem found is returned,
//! naming its dotted key.

use super::*;
use crate::error::{Error, Result};

impl Scene {
    /// Check every value; the first problem found is returned, naming its key.
    pub fn validate(&self) -> Result<()> {
        self.validate_name()?;
        self.validate_geometry()?;
        self.validate_fluid()?;
        self.validate_eos()?;
        self.validate_terms()?;
        self.validate_time()?;
        self.validate_output()?;
        self.validate_guards()?;
        self.validate_wall_settings()?;
        self.validate_nozzles()?;
        self.validate_symmetry()?;
        self.validate_outflow()?;
        self.validate_gauges()?;
        self.validate_probes()?;
        self.validate_blocks()?;
        self.validate_walls()?;
        Ok(())
    }

    /// The name is the default output folder, so one plain file name.
    fn validate_name(&self) -> Result<()> {
        // The name is the default output folder (out/<name>), so it must be one plain file name.
        let bad_name = self.name.is_empty()
            || self.name == "."
            || self.name == ".."
            || self.name.len() > 200
            || self.name.chars().any(|c| c == '/' || c == '\\' || c.is_control());
        if bad_name {
            return Err(Error::input(
                "name",
                format!(
                    "expected a plain file name, the default output folder out/<name> (no '/' or '\\', not empty, '.' or '..'), got `{}`",
                    printable(&self.name)
                ),
            ));
        }
        Ok(())
    }

    /// dim, dx, h_over_dx, gravity and the domain (a periodic axis a whole number of dx long,
    /// at least 3 kernel supports).
    fn validate_geometry(&self) -> Result<()> {
        let d = self.dim;
        if d != 2 && d != 3 {
            return Err(Error::input("dim", format!("expected 2 or 3, got {d}")));
        }
        positive("dx", self.dx)?;
        positive("h_over_dx", self.h_over_dx)?;
        if !(0.5..=3.0).contains(&self.h_over_dx) {
            return Err(Error::input("h_over_dx", format!("expected a value in [0.5, 3], got {}", self.h_over_dx)));
        }
        vector("gravity", &self.gravity, d, true)?;
        vector("domain.min", &self.domain.min, d, false)?;
        vector("domain.max", &self.domain.max, d, false)?;
        for a in 0..d {
            if !(self.domain.max[a] - self.domain.min[a]).is_finite() {
                return Err(Error::input(
                    "domain.max",
                    format!(
                        "expected a finite extent on axis {a}, got {} - {}",
                        self.domain.max[a], self.domain.min[a]
                    ),
                ));
            }
            if self.domain.max[a] <= self.domain.min[a] {
                return Err(Error::input(
                    "domain.max",
                    format!(
                        "expected domain.max > domain.min on axis {a}, got {} <= {}",
                        self.domain.max[a], self.domain.min[a]
                    ),
                ));
            }
        }
        if !self.domain.periodic.is_empty() && self.domain.periodic.len() != d {
            return Err(Error::input(
                "domain.periodic",
                format!("expected {d} flags, got {}", self.domain.periodic.len()),
            ));
        }
        for a in 0..d {
            if self.periodic(a) {
                let len = self.domain.max[a] - self.domain.min[a];
                let cells = len / self.dx;
                if (cells - cells.round()).abs() > 1e-6 * cells.max(1.0) {
                    return Err(Error::input(
                        "domain",
                        format!("periodic axis {a}: length {len} must be a whole number of dx ({}), got {cells:.4} spacings", self.dx),
                    ));
                }
                if len < 3.0 * 2.0 * self.h() {
                    return Err(Error::input(
                        "domain",
                        format!(
                            "periodic axis {a}: length {len} must be at least 3 kernel supports (6h = {})",
                            6.0 * self.h()
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// `[fluid]` and `[fluid.power_law]`.
    fn validate_fluid(&self) -> Result<()> {
        positive("fluid.rho0", self.fluid.rho0)?;
        non_negative("fluid.viscosity", self.fluid.viscosity)?;
        non_negative("fluid.surface_tension", self.fluid.surface_tension)?;
        match (self.fluid.rheology, &self.fluid.power_law) {
            (Rheology::PowerLaw, None) => {
                return Err(Error::input("fluid.power_law", "rheology = \"power-law\" needs a [fluid.power_law] table (consistency, flow_index, viscosity_min, viscosity_max)"))
            }
            (Rheology::Newtonian, Some(_)) => {
                return Err(Error::input("fluid.power_law", "given, but fluid.rheology is \"newtonian\"; set rheology = \"power-law\""))
            }
            (Rheology::PowerLaw, Some(pl)) => {
                positive("fluid.power_law.consistency", pl.consistency)?;
                positive("fluid.power_law.flow_index", pl.flow_index)?;
                positive("fluid.power_law.viscosity_min", pl.viscosity_min)?;
                positive("fluid.power_law.viscosity_max", pl.viscosity_max)?;
                if pl.viscosity_max < pl.viscosity_min {
                    return Err(Error::input("fluid.power_law.viscosity_max", "expected viscosity_max >= viscosity_min"));
                }
                match (pl.mode, pl.limiting_viscosity) {
                    (PowerLawMode::Limiting, None) => {
                        return Err(Error::input("fluid.power_law.limiting_viscosity", "mode = \"limiting\" needs limiting_viscosity (Pa s)"))
                    }
                    (PowerLawMode::Limiting, Some(v)) => positive("fluid.power_law.limiting_viscosity", v)?,
                    (PowerLawMode::ShearDependent, Some(_)) => {
                        return Err(Error::input("fluid.power_law.limiting_viscosity", "only used with mode = \"limiting\""))
                    }
                    _ => {}
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// `[eos]` and jet_speed: exactly one reference speed, eos.v_ref (or jet_speed) or eos.c0.
    fn validate_eos(&self) -> Result<()> {
        positive("eos.p0_factor", self.eos.p0_factor)?;
        if !(self.eos.gamma.is_finite() && self.eos.gamma > 1.0) {
            return Err(Error::input("eos.gamma", format!("expected a finite number > 1, got {}", self.eos.gamma)));
        }
        if let Some(v) = self.jet_speed {
            positive("jet_speed", v)?;
        }
        match (self.eos.v_ref.or(self.jet_speed.filter(|_| self.eos.c0.is_none())), self.eos.c0) {
            (None, None) => {
                return Err(Error::input(
                    "eos.v_ref",
                    "every scene must state its reference speed: eos.v_ref (m/s), eos.c0, or jet_speed",
                ))
            }
            (Some(_), Some(_)) => return Err(Error::input("eos.c0", "give either eos.v_ref or eos.c0, not both")),
            (Some(v), None) => positive("eos.v_ref", v)?,
            (None, Some(c)) => positive("eos.c0", c)?,
        }
        Ok(())
    }

    /// `[terms]`: the coefficients of each term.
    fn validate_terms(&self) -> Result<()> {
        let av = &self.terms.artificial_viscosity;
        non_negative("terms.artificial_viscosity.alpha", av.alpha)?;
        non_negative("terms.artificial_viscosity.beta", av.beta)?;
        let st = &self.terms.artificial_stress;
        if st.preset == StressPreset::Off && (st.lambda1.is_some() || st.lambda2.is_some() || st.exponent.is_some()) {
            return Err(Error::input(
                "terms.artificial_stress.preset",
                "lambda1/lambda2/exponent given but preset = \"off\"; choose \"paper\" or \"monaghan\"",
            ));
        }
        if let Some((l1, l2, n)) = st.resolved() {
            non_negative("terms.artificial_stress.lambda1", l1)?;
            non_negative("terms.artificial_stress.lambda2", l2)?;
            positive("terms.artificial_stress.exponent", n)?;
        }
        non_negative("terms.xsph.epsilon", self.terms.xsph.epsilon)?;
        if self.terms.xsph.epsilon > 1.0 {
            return Err(Error::input(
                "terms.xsph.epsilon",
                format!("expected a value in [0, 1], got {}", self.terms.xsph.epsilon),
            ));
        }
        non_negative("terms.density_diffusion.delta", self.terms.density_diffusion.delta)?;
        if self.terms.density_diffusion.delta > 1.0 {
            return Err(Error::input(
                "terms.density_diffusion.delta",
                format!("expected a value in [0, 1], got {}", self.terms.density_diffusion.delta),
            ));
        }
        let sh = &self.terms.shifting;
        non_negative("terms.shifting.coefficient", sh.coefficient)?;
        if sh.coefficient > 100.0 {
            return Err(Error::input(
                "terms.shifting.coefficient",
                format!("expected a value in [0, 100], got {}", sh.coefficient),
            ));
        }
        if let Some(u) = sh.reference_speed {
            positive("terms.shifting.reference_speed", u)?;
        }
        if sh.enabled && self.shifting_speed().is_none() {
            return Err(Error::input(
                "terms.shifting.reference_speed",
                "expected a positive speed (m/s): the scene sets eos.c0, so there is no eos.v_ref to default to",
            ));
        }
        Ok(())
    }

    /// `[time]`.
    fn validate_time(&self) -> Result<()> {
        positive("time.t_end", self.time.t_end)?;
        for (k, v) in [
            ("time.cfl", self.time.cfl),
            ("time.force_factor", self.time.force_factor),
            ("time.viscous_factor", self.time.viscous_factor),
        ] {
            positive(k, v)?;
            if v > 1.0 {
                return Err(Error::input(k, format!("expected a value in (0, 1], got {v}")));
            }
        }
        if let Some(o) = self.time.output_interval {
            positive("time.output_interval", o)?;
        }
        Ok(())
    }

    /// `[output]`: the surface reconstruction is of 3-D flows only.
    fn validate_output(&self) -> Result<()> {
        if self.output.surface && self.dim != 3 {
            return Err(Error::input(
                "output.surface",
                format!(
                    "expected false in a {}-D scene: a surface is reconstructed for 3-D scenes only (dim = 3)",
                    self.dim
                ),
            ));
        }
        Ok(())
    }

    /// `[guards]`.
    fn validate_guards(&self) -> Result<()> {
        positive("guards.density_band", self.guards.density_band)?;
        if !(self.guards.min_dt_fraction.is_finite() && (0.0..1.0).contains(&self.guards.min_dt_fraction)) {
            return Err(Error::input(
                "guards.min_dt_fraction",
                format!("expected a value in [0, 1), got {}", self.guards.min_dt_fraction),
            ));
        }
        if let Some(f) = self.guards.min_pair_fraction {
            if !(f.is_finite() && f > 0.0 && f <= 1.0) {
                return Err(Error::input(
                    "guards.min_pair_fraction",
                    format!("expected a fraction in (0, 1], got {f}"),
                ));
            }
        }
        Ok(())
    }

    /// `[walls]`.
    fn validate_wall_settings(&self) -> Result<()> {
        if let Some(l) = self.walls.layers {
            if l == 0 || l > 10 {
                return Err(Error::input("walls.layers", format!("expected 1 to 10 layers, got {l}")));
            }
        }
        Ok(())
    }

    /// `[[nozzle]]`: each inside the domain unless beyond a symmetry plane (then
    /// `validate_symmetry` checks that it mirrors a kept one).
    fn validate_nozzles(&self) -> Result<()> {
        let d = self.dim;
        for (i, n) in self.nozzles.iter().enumerate() {
            let f = |k: &str| format!("nozzle.{i}.{k}");
            vector(&f("centre"), &n.centre, d, false)?;
            vector(&f("direction"), &n.direction, d, false)?;
            let big = n.direction.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if big == 0.0 || big * n.direction.iter().map(|x| (x / big).powi(2)).sum::<f64>().sqrt() < 1e-12 {
                return Err(Error::input(f("direction"), "expected a non-zero vector"));
            }
            positive(&f("diameter"), n.diameter)?;
            if n.diameter < self.dx {
                return Err(Error::input(
                    f("diameter"),
                    format!("expected at least dx = {}, got {}", self.dx, n.diameter),
                ));
            }
            match n.speed.or(self.jet_speed) {
                None => return Err(Error::input(f("speed"), "expected a speed (m/s), or a top-level jet_speed")),
                Some(v) => positive(&f("speed"), v)?,
            }
            if let Some(l) = n.buffer_layers {
                if l == 0 || l > 20 {
                    return Err(Error::input(f("buffer_layers"), format!("expected 1 to 20, got {l}")));
                }
            }
            // A nozzle beyond a symmetry plane is the mirror image of a kept one, and not built.
            if self.beyond_symmetry(&n.centre).is_none() {
                for a in 0..d {
                    if n.centre[a] < self.domain.min[a] || n.centre[a] > self.domain.max[a] {
                        return Err(Error::input(f("centre"), "the nozzle lies outside the domain"));
                    }
                }
            }
        }
        Ok(())
    }

    /// `[outflow]`: a sphere (centre, radius) or a box (min, max).
    fn validate_outflow(&self) -> Result<()> {
        let d = self.dim;
        if let Some(o) = &self.outflow {
            match o.shape {
                OutflowShape::Sphere => {
                    vector("outflow.centre", &o.centre, d, false)?;
                    positive("outflow.radius", o.radius.unwrap_or(f64::NAN))?;
                    if !o.min.is_empty() || !o.max.is_empty() {
                        return Err(Error::input("outflow.min", "min/max are for shape = \"box\""));
                    }
                }
                OutflowShape::Box => {
                    vector("outflow.min", &o.min, d, false)?;
                    vector("outflow.max", &o.max, d, false)?;
                    if o.radius.is_some() || !o.centre.is_empty() {
                        return Err(Error::input("outflow.radius", "centre/radius are for shape = \"sphere\""));
                    }
                    if (0..d).any(|a| o.max[a] <= o.min[a]) {
                        return Err(Error::input("outflow.max", "expected max > min on every axis"));
                    }
                }
            }
        }
        Ok(())
    }

    /// `[probes]`.
    fn validate_probes(&self) -> Result<()> {
        let d = self.dim;
        if let Some(p) = &self.probes {
            vector("probes.centre", &p.centre, d, false)?;
            positive("probes.impingement_radius", p.impingement_radius)?;
            if p.radii.is_empty() {
                return Err(Error::input("probes.radii", "expected at least one radius"));
            }
            for r in &p.radii {
                positive("probes.radii", *r)?;
            }
        }
        Ok(())
    }

    /// `[[block]]`: a box inside the domain at least dx wide, or a mesh, and its initial field.
    fn validate_blocks(&self) -> Result<()> {
        let d = self.dim;
        for (i, b) in self.blocks.iter().enumerate() {
            let f = |k: &str| format!("block.{i}.{k}");
            if b.mesh.is_some() {
                self.validate_mesh_block(i, b)?;
                self.validate_block_velocity(i, b)?;
                continue;
            }
            self.validate_shape(i, b)?;
            vector(&f("min"), &b.min, d, false)?;
            vector(&f("max"), &b.max, d, false)?;
            self.validate_block_velocity(i, b)?;
            for a in 0..d {
                if b.max[a] - b.min[a] < self.dx * (1.0 - 1e-9) {
                    return Err(Error::input(
                        f("max"),
                        format!("expected the block to be at least dx = {} wide on axis {a}", self.dx),
                    ));
                }
                let tol = 1e-9 * (self.domain.max[a] - self.domain.min[a]);
                if b.min[a] < self.domain.min[a] - tol || b.max[a] > self.domain.max[a] + tol {
                    return Err(Error::input(
                        f("min"),
                        format!(
                            "fluid block [{:?}, {:?}] lies outside the domain [{:?}, {:?}]",
                            b.min, b.max, self.domain.min, self.domain.max
                        ),
                    ));
                }
            }
            match (b.initial, b.speed) {
                (Initial::TaylorGreen, None) => {
                    return Err(Error::input(f("speed"), "initial = \"taylor-green\" needs speed (m/s)"))
                }
                (Initial::TaylorGreen, Some(u)) => positive(&f("speed"), u)?,
                (_, Some(_)) => return Err(Error::input(f("speed"), "only used with initial = \"taylor-green\"")),
                _ => {}
            }
            if b.initial == Initial::Hydrostatic && self.gravity.iter().all(|g| *g == 0.0) {
                return Err(Error::input(f("initial"), "\"hydrostatic\" needs a non-zero gravity"));
            }
        }
        Ok(())
    }

    /// `[[wall]]`: a box with its sides, or a mesh.
    fn validate_walls(&self) -> Result<()> {
        let d = self.dim;
        for (i, w) in self.wall_boxes.iter().enumerate() {
            let f = |k: &str| format!("wall.{i}.{k}");
            if let Some(m) = &w.mesh {
                if m.is_empty() {
                    return Err(Error::input(f("mesh"), "expected the path of a closed surface mesh"));
                }
                for (key, given) in
                    [("min", !w.min.is_empty()), ("max", !w.max.is_empty()), ("sides", !w.sides.is_empty())]
                {
                    if given {
                        return Err(Error::input(
                            f(key),
                            "a mesh wall is the mesh's surface; expected no min, max or sides with mesh",
                        ));
                    }
                }
                vector(&f("velocity"), &w.velocity, d, true)?;
                continue;
            }
            if w.solid.is_some() {
                return Err(Error::input(f("solid"), "only for a mesh wall (mesh = \"part.stl\")"));
            }
            vector(&f("min"), &w.min, d, false)?;
            vector(&f("max"), &w.max, d, false)?;
            vector(&f("velocity"), &w.velocity, d, true)?;
            for a in 0..d {
                if w.max[a] <= w.min[a] {
                    return Err(Error::input(f("max"), format!("expected max > min on axis {a}")));
                }
            }
            for s in &w.sides {
                match side_axis(s) {
                    Some((a, _)) if a < d => {
                        if self.periodic(a) {
                            return Err(Error::input(f("sides"), format!("side `{s}` is on periodic axis {a}")));
                        }
                    }
                    _ => {
                        return Err(Error::input(
                            f("sides"),
                            format!(
                                "expected sides among -x, +x, -y, +y{}, got `{}`",
                                if d == 3 { ", -z, +z" } else { "" },
                                printable(s)
                            ),
                        ))
                    }
                }
            }
            if w.inverted {
                return Err(Error::input(f("inverted"), "not supported yet; expected false"));
            }
        }
        Ok(())
    }

    /// Symmetry planes: a known axis, on a face of the domain, not periodic, one per axis; no
    /// block reaching beyond one; a nozzle beyond one must be a kept nozzle's mirror image.
    fn validate_symmetry(&self) -> Result<()> {
        let d = self.dim;
        let mut axes = Vec::new();
        for (k, p) in self.symmetry.iter().enumerate() {
            let f = |key: &str| format!("symmetry.{k}.{key}");
            let letters = if d == 3 { "\"x\", \"y\" or \"z\"" } else { "\"x\" or \"y\"" };
            let a = p
                .axis_index()
                .filter(|&a| a < d)
                .ok_or_else(|| Error::input(f("axis"), format!("expected {letters}, got `{}`", printable(&p.axis))))?;
            if self.periodic(a) {
                return Err(Error::input(
                    f("axis"),
                    format!("axis {} is periodic; a symmetry plane needs an open axis", p.axis),
                ));
            }
            if axes.contains(&a) {
                return Err(Error::input(
                    f("axis"),
                    format!("a second plane on axis {}; expected at most one per axis", p.axis),
                ));
            }
            axes.push(a);
            let (lo, hi) = (self.domain.min[a], self.domain.max[a]);
            let tol = 1e-9 * (hi - lo);
            if !p.position.is_finite() || ((p.position - lo).abs() > tol && (p.position - hi).abs() > tol) {
                return Err(Error::input(
                    f("position"),
                    format!(
                        "expected a face of the domain on axis {} (domain.min = {lo} or domain.max = {hi}: the domain is the simulated half), got {}",
                        p.axis, p.position
                    ),
                ));
            }
            for (i, b) in self.blocks.iter().enumerate().filter(|(_, b)| b.mesh.is_none() && b.min.len() == d) {
                let (out_lo, out_hi) = (b.min[a] < lo - tol, b.max[a] > hi + tol);
                if ((p.position - lo).abs() <= tol && out_lo) || ((p.position - hi).abs() <= tol && out_hi) {
                    return Err(Error::input(
                        f("position"),
                        format!(
                            "block {i} [{:?}, {:?}] reaches beyond the plane at {} = {}: its particles would straddle it; cut the block at the plane",
                            b.min, b.max, p.axis, p.position
                        ),
                    ));
                }
            }
        }
        for (i, n) in self.nozzles.iter().enumerate() {
            let Some(k) = self.beyond_symmetry(&n.centre) else { continue };
            let a = self.symmetry[k].axis_index().unwrap_or(0);
            let pos = self.symmetry[k].position;
            let mirrored = |v: &[f64], point: bool| -> Vec<f64> {
                let mut w = v.to_vec();
                w[a] = if point { 2.0 * pos - w[a] } else { -w[a] };
                w
            };
            let close = |u: &[f64], v: &[f64], scale: f64| u.iter().zip(v).all(|(x, y)| (x - y).abs() <= 1e-9 * scale);
            let (c, dir) = (mirrored(&n.centre, true), mirrored(&n.direction, false));
            let scale = (0..d).map(|b| self.domain.max[b] - self.domain.min[b]).fold(0.0, f64::max);
            let twin = self.nozzles.iter().enumerate().any(|(j, m)| {
                let dir_norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
                j != i
                    && close(&m.centre, &c, scale)
                    && close(
                        &m.direction.iter().map(|x| x / dir_norm(&m.direction)).collect::<Vec<_>>(),
                        &dir.iter().map(|x| x / dir_norm(&dir)).collect::<Vec<_>>(),
                        1.0,
                    )
                    && m.diameter == n.diameter
                    && m.speed == n.speed
                    && m.profile == n.profile
            });
            if !twin {
                return Err(Error::input(
                    format!("nozzle.{i}.centre"),
                    format!(
                        "the nozzle lies beyond the symmetry plane at {} = {pos} and is not the mirror image of another nozzle (same diameter, speed and profile, centre and direction mirrored): a scene with symmetry planes must be symmetric about them (symmetry = \"none\" runs the whole domain)",
                        self.symmetry[k].axis
                    ),
                ));
            }
        }
        Ok(())
    }
    /// A block's shape against its dimension and box.
    fn validate_shape(&self, i: usize, b: &FluidBlock) -> Result<()> {
        let f = |k: &str| format!("block.{i}.{k}");
        let three =
            matches!(b.shape, Shape::CylinderX | Shape::CylinderY | Shape::CylinderZ | Shape::Cylinder | Shape::Sphere);
        let two = matches!(b.shape, Shape::Circle | Shape::Slot);
        if three && self.dim != 3 {
            return Err(Error::input(
                f("shape"),
                "this shape needs dim = 3; in 2-D use \"box\" (a strip), \"circle\", \"slot\" or \"ellipsoid\"",
            ));
        }
        if two && self.dim != 2 {
            return Err(Error::input(
                f("shape"),
                "this shape needs dim = 2; in 3-D use \"sphere\", \"cylinder\" or \"ellipsoid\"",
            ));
        }
        if b.min.len() != self.dim || b.max.len() != self.dim {
            return Ok(()); // reported with min and max
        }
        let w: Vec<f64> = (0..self.dim).map(|a| b.max[a] - b.min[a]).collect();
        let equal = w.iter().all(|x| (x - w[0]).abs() <= 1e-9 * w[0].abs());
        if matches!(b.shape, Shape::Sphere | Shape::Circle) && !equal {
            return Err(Error::input(f("max"), format!("a sphere or circle needs a box of equal sides, got {w:?}; use shape = \"ellipsoid\" for an ellipsoid")));
        }
        if b.shape == Shape::Cylinder && b.cylinder_axis().is_none() {
            return Err(Error::input(f("shape"), format!("\"cylinder\" needs a box with two equal sides (the cross-section) and a third that differs (the axis), got {w:?}; or name the axis: \"cylinder-x\", \"cylinder-y\", \"cylinder-z\"")));
        }
        Ok(())
    }

    /// A block's velocity, velocity_centre, velocity_gradient and angular_velocity.
    fn validate_block_velocity(&self, i: usize, b: &FluidBlock) -> Result<()> {
        let f = |k: &str| format!("block.{i}.{k}");
        let d = self.dim;
        vector(&f("velocity"), &b.velocity, d, true)?;
        vector(&f("velocity_centre"), &b.velocity_centre, d, true)?;
        if !b.velocity_gradient.is_empty() {
            if b.velocity_gradient.len() != d || b.velocity_gradient.iter().any(|r| r.len() != d) {
                return Err(Error::input(
                    f("velocity_gradient"),
                    format!("expected {d} rows of {d} numbers (∂v_a/∂x_b in 1/s, dim = {d})"),
                ));
            }
            for row in &b.velocity_gradient {
                vector(&f("velocity_gradient"), row, d, false)?;
            }
        }
        let spin = if d == 2 { 1 } else { 3 };
        if !b.angular_velocity.is_empty() {
            if b.angular_velocity.len() != spin {
                return Err(Error::input(
                    f("angular_velocity"),
                    format!(
                        "expected {spin} component{} in {d}-D (rad/s), got {}",
                        if spin == 1 { "" } else { "s" },
                        b.angular_velocity.len()
                    ),
                ));
            }
            vector(&f("angular_velocity"), &b.angular_velocity, spin, false)?;
        }
        Ok(())
    }

    /// A mesh block: a readable path, no box or shape, the velocity fields as for boxes.
    fn validate_mesh_block(&self, i: usize, b: &FluidBlock) -> Result<()> {
        let f = |k: &str| format!("block.{i}.{k}");
        for (key, given) in [("min", !b.min.is_empty()), ("max", !b.max.is_empty()), ("shape", b.shape != Shape::Box)] {
            if given {
                return Err(Error::input(
                    f(key),
                    "a mesh block fills the mesh's inside; expected no min, max or shape with mesh",
                ));
            }
        }
        if b.initial == Initial::TaylorGreen {
            return Err(Error::input(f("initial"), "a mesh block takes \"uniform\" or \"hydrostatic\""));
        }
        if b.initial == Initial::Hydrostatic && self.up_axis().is_none_or(|_| self.gravity.iter().all(|g| *g == 0.0)) {
            return Err(Error::input(f("initial"), "\"hydrostatic\" needs a non-zero gravity along one axis"));
        }
        if (!b.velocity_gradient.is_empty() || !b.angular_velocity.is_empty()) && b.velocity_centre.is_empty() {
            return Err(Error::input(
                f("velocity_centre"),
                "a mesh block's velocity_gradient or angular_velocity needs velocity_centre (the point it acts about)",
            ));
        }
        Ok(())
    }
    fn validate_gauges(&self) -> Result<()> {
        let d = self.dim;
        let mut names = std::collections::HashSet::new();
        for (i, g) in self.gauges.iter().enumerate() {
            let f = |k: &str| format!("gauge.{i}.{k}");
            let ok_name =
                !g.name.is_empty() && g.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !ok_name {
                return Err(Error::input(
                    f("name"),
                    format!(
                        "expected a name of letters, digits, _ or - (a gauges.csv column prefix), got `{}`",
                        printable(&g.name)
                    ),
                ));
            }
            if !names.insert(g.name.as_str()) {
                return Err(Error::input(
                    f("name"),
                    format!("`{}` names another gauge too; expected unique names", g.name),
                ));
            }
            vector(&f("position"), &g.position, d, false)?;
            for a in 0..d {
                let tol = 1e-9 * (self.domain.max[a] - self.domain.min[a]);
                if g.position[a] < self.domain.min[a] - tol || g.position[a] > self.domain.max[a] + tol {
                    return Err(Error::input(
                        f("position"),
                        format!(
                            "expected a point inside the domain [{:?}, {:?}], got {:?}",
                            self.domain.min, self.domain.max, g.position
                        ),
                    ));
                }
            }
            if let Some(t) = g.interval {
                if !(t == 0.0 || t.is_finite() && t > 0.0) {
                    return Err(Error::input(
                        f("interval"),
                        format!("expected a positive finite number of seconds, or 0 for every step, got {t}"),
                    ));
                }

                let first = self.gauge_interval();
                if t != first {
                    return Err(Error::input(
                        f("interval"),
                        format!("all gauges share one sampling clock (gauges.csv has one time column); expected {first}, as the first gauge that states one, or no interval"),
                    ));
                }
            }
            match (g.kind, g.dry_fraction) {
                (GaugeKind::Point, Some(t)) if !(t.is_finite() && t > 0.0 && t < 1.0) => {
                    return Err(Error::input(f("dry_fraction"), format!("expected a number in (0, 1), got {t}")));
                }
                (GaugeKind::Elevation, Some(_)) => {
                    return Err(Error::input(
                        f("dry_fraction"),
                        "only for kind = \"point\"; an elevation gauge finds the surface where the fluid fills half the kernel support",
                    ));
                }
                (GaugeKind::Wall, Some(_)) => {
                    return Err(Error::input(
                        f("dry_fraction"),
                        "only for kind = \"point\"; a wall gauge reads the wall particles, which always carry a pressure",
                    ));
                }
                _ => {}
            }
            if g.kind == GaugeKind::Elevation && self.up_axis().is_none() {
                return Err(Error::input(
                    f("kind"),
                    "an elevation gauge needs gravity along one axis (or none), to know which way is up",
                ));
            }
        }
        if let Some(first) = self.gauges.first() {
            let t = self.gauge_interval();
            // Every-step gauges (t = 0) are bounded by their steps when the simulation is built
            // (`Gauges::check`).
            if t > 0.0 && self.time.t_end / t > MAX_GAUGE_SAMPLES {
                let field = match self.gauges.iter().position(|g| g.interval.is_some()) {
                    Some(i) => format!("gauge.{i}.interval"),
                    None => "time.output_interval".to_string(),
                };
                return Err(Error::input(
                    field,
                    format!(
                        "the gauges (first: {}) would take {:.3e} samples to time.t_end; expected an interval of at least t_end / {MAX_GAUGE_SAMPLES:e} = {:e} s, got {t:e}",
                        first.name,
                        self.time.t_end / t,
                        self.time.t_end / MAX_GAUGE_SAMPLES
                    ),
                ));
            }
        }
        Ok(())
    }
}

pub(super) fn positive(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::input(field, format!("expected a positive finite number, got {v}")))
    }
}

fn non_negative(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::input(field, format!("expected a finite number >= 0, got {v}")))
    }
}

fn vector(field: &str, v: &[f64], dim: usize, may_be_empty: bool) -> Result<()> {
    if v.is_empty() && may_be_empty {
        return Ok(());
    }
    if v.len() != dim {
        return Err(Error::input(field, format!("expected {dim} components (dim = {dim}), got {}", v.len())));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(Error::input(field, format!("expected finite numbers, got {x}")));
    }
    Ok(())
}
