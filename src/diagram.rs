//! Persistence diagrams as plain data.
//!
//! An essential point (a class that never dies) has no death ([`PersistencePair::death`] is
//! `None`): the filtration's end is recorded once, on the [`Diagram`], rather than smuggled
//! into every point as a magic number.

use serde::{Deserialize, Serialize};

/// One point of a persistence diagram.
///
/// A point is 32 bytes and allocates nothing unless it winds or `cycles` are asked for: a
/// non-zero winding and the representative cycles live behind one optional box, so the
/// millions of points of a large graph cost little to build, hold and drop. In JSON the
/// winding and the cycles are plain optional keys of the point.
#[derive(Clone, Serialize, Deserialize)]
#[serde(try_from = "PairRecord", into = "PairRecord")]
pub struct PersistencePair {
    /// Filtration value at which the class is born.
    pub birth: f64,
    /// Filtration value at which it dies, or [`ESSENTIAL`] (see [`PersistencePair::death`]).
    /// A plain `f64` rather than an `Option` keeps the point at 32 bytes.
    death: f64,
    /// Components of the winding vector (0: none attached; its values, when not all zero,
    /// are in `extras`).
    winding_dim: u8,
    extras: Option<Box<PairExtras>>,
}

/// Shows what the point reports (an essential death as `None`, not its stored NaN).
impl std::fmt::Debug for PersistencePair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("PersistencePair");
        d.field("birth", &self.birth).field("death", &self.death());
        if let Some(w) = self.winding() {
            d.field("winding", &w);
        }
        if let Some(c) = self.cycle() {
            d.field("cycle", &c);
        }
        if let Some(c) = self.death_cycle() {
            d.field("death_cycle", &c);
        }
        d.finish()
    }
}

/// Points are equal when everything they report is (an essential death is a NaN inside).
impl PartialEq for PersistencePair {
    fn eq(&self, other: &Self) -> bool {
        self.birth == other.birth
            && self.death() == other.death()
            && self.winding() == other.winding()
            && self.cycle() == other.cycle()
            && self.cycle_directions() == other.cycle_directions()
            && self.death_cycle() == other.death_cycle()
    }
}

/// What few points carry: a non-zero winding, the representative cycles.
#[derive(Clone, Debug, Default, PartialEq)]
struct PairExtras {
    winding: [i32; 3],
    cycle: Option<Vec<usize>>,
    cycle_directions: Option<Vec<i8>>,
    death_cycle: Option<Vec<usize>>,
}

/// The death stored for an essential class: a NaN whose payload no arithmetic produces (a
/// NaN computed from numbers has none), so a NaN death given to [`PersistencePair::new`]
/// stays a NaN death, for the caller's checks to find.
const ESSENTIAL: f64 = f64::from_bits(0x7ff8_0000_0000_e55e);

/// The winding a loop that does not wind reports.
const NO_WINDING: [i32; 3] = [0; 3];

/// The serialised form of a point: birth, death and the optional keys.
#[derive(Clone, Serialize, Deserialize)]
struct PairRecord {
    birth: f64,
    death: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    winding: Option<Vec<i32>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    cycle: Option<Vec<usize>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    cycle_directions: Option<Vec<i8>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    death_cycle: Option<Vec<usize>>,
}

impl TryFrom<PairRecord> for PersistencePair {
    type Error = String;

    fn try_from(r: PairRecord) -> Result<Self, String> {
        let mut p = PersistencePair::new(r.birth, r.death);
        if let Some(w) = r.winding {
            p.set_winding(&w).map_err(|e| e.to_string())?;
        }
        if let Some(c) = r.cycle {
            p.set_cycle(c);
        }
        if let Some(d) = r.cycle_directions {
            let extras = p.extras_mut();
            if extras.cycle.as_ref().map(Vec::len) != Some(d.len()) {
                return Err("cycle_directions must have one entry per edge of cycle".into());
            }
            if d.iter().any(|&x| x != 1 && x != -1) {
                return Err("cycle_directions holds 1 or -1 per edge".into());
            }
            extras.cycle_directions = Some(d);
        }
        if let Some(c) = r.death_cycle {
            p.set_death_cycle(c);
        }
        Ok(p)
    }
}

impl From<PersistencePair> for PairRecord {
    fn from(p: PersistencePair) -> Self {
        let winding = p.winding().map(<[i32]>::to_vec);
        let death = p.death();
        let c = p.extras.map(|b| *b).unwrap_or_default();
        PairRecord {
            birth: p.birth,
            death,
            winding,
            cycle: c.cycle,
            cycle_directions: c.cycle_directions,
            death_cycle: c.death_cycle,
        }
    }
}

impl PersistencePair {
    /// A bare point with no winding or cycle attached; `death` is `None` for an essential
    /// class.
    pub fn new(birth: f64, death: Option<f64>) -> Self {
        PersistencePair {
            birth,
            death: death.unwrap_or(ESSENTIAL),
            winding_dim: 0,
            extras: None,
        }
    }

    /// Filtration value at which the class dies; `None` for an essential class.
    pub fn death(&self) -> Option<f64> {
        (!self.is_essential()).then_some(self.death)
    }

    /// Closes an essential class at `end` (the filtration's end); a point that dies keeps
    /// its death.
    pub fn close_at(&mut self, end: f64) {
        if self.is_essential() {
            self.death = end;
        }
    }

    fn extras_mut(&mut self) -> &mut PairExtras {
        self.extras.get_or_insert_with(Default::default)
    }

    /// Periodic quotient only, dimension 1: the loop's winding vector. Non-zero only for a
    /// loop that winds (its birth enlarges its component's winding lattice): then the sum of
    /// lattice shifts around its representative cycle. All zeros for every other loop.
    pub fn winding(&self) -> Option<&[i32]> {
        let dim = self.winding_dim as usize;
        (dim > 0).then(|| match &self.extras {
            Some(e) => &e.winding[..dim],
            None => &NO_WINDING[..dim],
        })
    }

    /// With `cycles` on, dimension 1: input indices of the edges of a representative cycle
    /// at birth, in the order of a closed walk that starts with the birth edge. Its shifts,
    /// summed along the walk (see [`PersistencePair::cycle_directions`]), equal the loop's
    /// winding. A walk may pass a vertex more than once when the loop's contractible
    /// representative must (it then goes round some earlier loops backwards).
    pub fn cycle(&self) -> Option<&[usize]> {
        self.extras.as_ref()?.cycle.as_deref()
    }

    /// With `cycles` on: one entry per edge of [`PersistencePair::cycle`], `1` when the walk
    /// goes from the edge's first endpoint to its second (its shift counts positively), `-1`
    /// against.
    pub fn cycle_directions(&self) -> Option<&[i8]> {
        self.extras.as_ref()?.cycle_directions.as_deref()
    }

    /// With `cycles` and triangles on, for a loop that dies: edges of a cycle still
    /// non-trivial just before its death.
    pub fn death_cycle(&self) -> Option<&[usize]> {
        self.extras.as_ref()?.death_cycle.as_deref()
    }

    /// Attaches a winding vector of 1 to 3 components. A zero vector allocates nothing.
    pub fn set_winding(&mut self, winding: &[i32]) -> Result<(), WindingLengthError> {
        let n = winding.len();
        if !(1..=3).contains(&n) {
            return Err(WindingLengthError(n));
        }
        let mut stored = NO_WINDING;
        stored[..n].copy_from_slice(winding);
        if stored != NO_WINDING {
            self.extras_mut().winding = stored;
        } else if let Some(e) = &mut self.extras {
            e.winding = NO_WINDING;
        }
        self.winding_dim = n as u8;
        Ok(())
    }

    /// Attaches a representative cycle at birth (edge indices, without directions).
    pub fn set_cycle(&mut self, cycle: Vec<usize>) {
        let c = self.extras_mut();
        c.cycle = Some(cycle);
        c.cycle_directions = None;
    }

    /// Attaches a representative cycle at birth as a closed walk: `(edge, direction)` pairs,
    /// direction `1` from the edge's first endpoint to its second and `-1` against.
    pub fn set_cycle_walk(&mut self, walk: Vec<(usize, i8)>) {
        let c = self.extras_mut();
        c.cycle_directions = Some(walk.iter().map(|&(_, d)| d.signum()).collect());
        c.cycle = Some(walk.into_iter().map(|(k, _)| k).collect());
    }

    /// Attaches a cycle alive just before death.
    pub fn set_death_cycle(&mut self, cycle: Vec<usize>) {
        self.extras_mut().death_cycle = Some(cycle);
    }

    /// True when the class never dies.
    pub fn is_essential(&self) -> bool {
        self.death.to_bits() == ESSENTIAL.to_bits()
    }

    /// The death, with an essential class closed at `end` (the filtration's end).
    pub fn death_or(&self, end: f64) -> f64 {
        self.death().unwrap_or(end)
    }

    /// `|death − birth|`, an essential class closed at `end`.
    pub fn lifetime(&self, end: f64) -> f64 {
        (self.death_or(end) - self.birth).abs()
    }

    /// True for a loop that winds: its birth gave its component a winding it did not hold.
    pub fn winds(&self) -> bool {
        self.winding().is_some_and(|w| w.iter().any(|&c| c != 0))
    }
}

/// A winding vector must have one component per periodic axis: 1, 2 or 3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("a winding vector has 1 to 3 components, not {0}")]
pub struct WindingLengthError(pub usize);

/// The points of one homological dimension.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Diagram {
    /// Homological dimension: 0 components, 1 loops, 2 voids (triangles only).
    pub dimension: usize,
    /// The points, in a deterministic order (by birth in filtration order, then death).
    pub pairs: Vec<PersistencePair>,
}

impl Diagram {
    /// Number of essential classes: the Betti number at the filtration's end.
    pub fn essential_count(&self) -> usize {
        self.pairs.iter().filter(|p| p.is_essential()).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_keys_and_round_trip() {
        let bare = PersistencePair::new(2.0, None);
        assert_eq!(
            serde_json::to_string(&bare).unwrap(),
            r#"{"birth":2.0,"death":null}"#
        );
        let mut p = PersistencePair::new(3.0, Some(1.0));
        p.set_winding(&[1, 0]).unwrap();
        p.set_cycle(vec![4, 2, 7]);
        assert_eq!(
            serde_json::to_string(&p).unwrap(),
            r#"{"birth":3.0,"death":1.0,"winding":[1,0],"cycle":[4,2,7]}"#
        );
        let back: PersistencePair =
            serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
        assert_eq!(back, p);
        assert_eq!(back.death_cycle(), None);
        let bare_back: PersistencePair =
            serde_json::from_str(r#"{"birth":2.0,"death":null}"#).unwrap();
        assert_eq!(bare_back, bare, "no extras box for a bare point");
        assert_eq!(std::mem::size_of::<PersistencePair>(), 32);
        let nan_death = PersistencePair::new(1.0, Some(f64::NAN));
        assert!(!nan_death.is_essential() && nan_death.death().unwrap().is_nan());
        assert!(PersistencePair::new(1.0, None).death().is_none());
        assert_eq!(
            format!("{:?}", PersistencePair::new(1.0, None)),
            "PersistencePair { birth: 1.0, death: None }"
        );
        assert!(p.set_winding(&[1, 2, 3, 4]).is_err());
        let bad: Result<PersistencePair, _> =
            serde_json::from_str(r#"{"birth":1.0,"death":null,"winding":[]}"#);
        assert!(bad.unwrap_err().to_string().contains("1 to 3 components"));
    }
}
