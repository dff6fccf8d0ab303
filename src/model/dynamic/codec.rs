//! The dynamic levels' state as a serialized FMU state holds it.

use super::*;

impl<const D: usize, C: NodeModel<D>> Engine<D, C> {
    /// The state as a serialized FMU state holds it: [`Engine::encode_head`], then the held
    /// linearization (last, so that a [`Backup`] can keep it while it does not change).
    pub(super) fn encode(&self, w: &mut ByteWriter) {
        self.encode_head(w);
        self.chain.encode_linearization(w);
    }

    /// Everything [`Engine::encode`] writes but the held linearization.
    pub(super) fn encode_head(&self, w: &mut ByteWriter) {
        w.f64s(self.chain.lengths());
        w.f64(self.chain.top_rate());
        w.f64(self.chain.top_accel());
        w.f64s(&self.y);
        w.f64(self.drift);
        self.anchor.encode(w);
        self.stepper.encode(w);
        w.bool(self.end.held);
        if self.end.held {
            let e = &self.end;
            for v in [e.att.position, e.att.velocity, e.att.acceleration, e.wind] {
                v.iter().for_each(|&x| w.f64(x));
            }
            w.f64(e.max_step);
            w.f64(e.omega);
            e.quadrand.iter().for_each(|&x| w.f64(x));
            w.f64_block(&self.end_slope);
        }
        self.mean_force.iter().for_each(|&x| w.f64(x));
    }

    pub(super) fn decode(params: &Parameters, r: &mut ByteReader) -> Result<Self, String> {
        let lengths = r.f64s()?;
        if lengths.is_empty() || lengths.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
            return Err("link lengths must be positive and finite".into());
        }
        let (rate, accel) = (r.f64()?, r.f64()?);
        let y = r.f64s()?;
        let n = lengths.len();
        if y.len() != 2 * D * n {
            return Err(format!(
                "state vector of {} numbers does not fit {n} links in {D} dimensions",
                y.len()
            ));
        }
        if y.iter().any(|v| !v.is_finite()) {
            return Err("the node positions and velocities must be finite".into());
        }
        let mut chain = C::build(params, lengths);
        chain.set_top(chain.lengths()[0], rate, accel);
        let drift = r.f64()?;
        let anchor = Anchor::decode(r)?;
        let stepper = Stepper::decode(params, r)?;
        let mut end_slope = vec![0.0; 2 * D * n];
        let end = if !r.bool()? {
            EndPoint::none()
        } else {
            let mut v = [Vector::<D>::zeros(); 4];
            for x in v.iter_mut().flat_map(|v| v.iter_mut()) {
                *x = r.f64()?;
            }
            let (max_step, omega) = (r.f64()?, r.f64()?);
            let mut quadrand = [0.0; 3];
            for x in quadrand.iter_mut() {
                *x = r.f64()?;
            }
            for x in end_slope.iter_mut() {
                *x = r.f64()?;
            }
            let finite = v.iter().all(|v| v.iter().all(|x| x.is_finite()))
                && quadrand.iter().all(|x| x.is_finite())
                && end_slope.iter().all(|x| x.is_finite());
            if !(finite && max_step > 0.0 && omega.is_finite() && omega >= 0.0) {
                return Err("the end-of-step evaluation must be finite".into());
            }
            EndPoint {
                held: true,
                att: Attachment {
                    position: v[0],
                    velocity: v[1],
                    acceleration: v[2],
                },
                wind: v[3],
                max_step,
                omega,
                quadrand,
                outputs: Outputs::default(),
                has_outputs: false,
            }
        };
        let mut mean_force = Vector3::zeros();
        for x in mean_force.iter_mut() {
            *x = r.f64()?;
        }
        if !mean_force.iter().all(|x| x.is_finite()) {
            return Err("the mean top force must be finite".into());
        }
        chain.decode_linearization(r)?;
        Ok(Engine {
            chain,
            scratch: y.clone(),
            absolute: y.clone(),
            acc: vec![0.0; D * n],
            y,
            stepper,
            drift,
            anchor,
            work: u64::MAX,
            end,
            end_slope,
            mean_force,
        })
    }
}
