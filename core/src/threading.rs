//! Threading state (S0 M5.5, M8.3): the Threading Cache, the Executive Control Buffer, and the
//! bookkeeping that lets the ECB advance to the next candidate when an executed one brings no
//! BSOR+ or satiation within its patience window.
//!
//! Two outcomes are tracked, as S0 distinguishes them: a candidate with no satiation within
//! the window has its CS relaxed (M5.4 relaxation rule), and one that also brought no BSOR+
//! is abandoned so the ECB advances to the next (M5.5); satiation tightens CS.
//!
//! A candidate that failed is remembered together with the context (anchor) it failed in; it
//! is skipped in any context at least `cs_exact`-similar to that one, and stays eligible
//! elsewhere ("failed here" is not "fails everywhere"; see spec-notes §9). The memory outlives
//! a departure from the context, so an agent that bumps, withdraws and comes back does not
//! retry the same failure forever; it holds the last `MAX_REJECTED` failures and is cleared,
//! with the cache, at a satiation event of the drive they were pursued for (M8.4).

use serde::{Deserialize, Serialize};

use crate::association::{AssociationId, dot};

/// What the Executive Control Buffer holds (S0 Eq. 35–36 notes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(tag = "ecb", content = "association", rename_all = "snake_case")]
pub enum EcbContent {
    /// The real-time incoming state.
    #[default]
    Incoming,
    /// A candidate re-evoked from the Threading Cache (or, undirected, a recalled association).
    Recalled(AssociationId),
}

/// An executed learned candidate awaiting its outcome.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pending {
    /// The association whose action was executed.
    pub id: AssociationId,
    /// When it was first executed in this run of cycles.
    pub cycle: u64,
    /// Whether it was a partial match (sim < cs_exact), which CS tightening/relaxation applies to.
    pub partial: bool,
    /// The anchor it was executed in.
    pub anchor: Vec<f32>,
    /// Whether a BSOR+ followed (the imagined trajectory looked viable).
    pub bsor_plus: bool,
    /// Whether a BSOR+ already extended its window.
    pub extended: bool,
}

/// Everything threading carries between cycles (state, checkpointed).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ThreadingState {
    /// The Threading Cache: ranked (id, IF·sim), at most K_TC.
    pub cache: Vec<(AssociationId, f32)>,
    /// The ECB.
    pub ecb: EcbContent,
    /// Executed candidates awaiting BSOR+ or satiation.
    pub pending: Vec<Pending>,
    /// Candidates that failed, with the anchor of the context they failed in.
    pub rejected: Vec<(AssociationId, Vec<f32>)>,
}

/// Most failures remembered at once.
const MAX_REJECTED: usize = 64;

impl ThreadingState {
    /// The failures that apply in `anchor`'s context (each failed in a context at least
    /// `cs_exact`-similar to it), sorted and deduplicated, into `out`: one pass over the
    /// memory per cycle, so that skipping them costs a lookup per candidate.
    pub fn rejected_here(&self, anchor: &[f32], cs_exact: f32, out: &mut Vec<AssociationId>) {
        out.clear();
        out.extend(
            self.rejected
                .iter()
                .filter(|(_, a)| dot(a, anchor) >= cs_exact)
                .map(|(id, _)| *id),
        );
        out.sort_unstable();
        out.dedup();
    }

    /// Note that `id` was executed now (unless already awaiting an outcome).
    pub fn note_executed(&mut self, id: AssociationId, cycle: u64, partial: bool, anchor: &[f32]) {
        if !self.pending.iter().any(|p| p.id == id) {
            self.pending.push(Pending {
                id,
                cycle,
                partial,
                anchor: anchor.to_vec(),
                bsor_plus: false,
                extended: false,
            });
        }
    }

    /// A BSOR+ this cycle: every pending candidate looked viable.
    pub fn note_bsor_plus(&mut self) {
        for p in &mut self.pending {
            p.bsor_plus = true;
        }
    }

    /// Take the pending candidates whose patience ran out. A BSOR+ (the trajectory looked
    /// viable) buys a candidate one more window, once.
    pub fn take_expired(&mut self, now: u64, patience: u32) -> Vec<Pending> {
        let mut expired = Vec::new();
        let mut kept = Vec::new();
        for mut p in std::mem::take(&mut self.pending) {
            if now < p.cycle + patience as u64 {
                kept.push(p);
            } else if p.bsor_plus && !p.extended {
                p.extended = true;
                p.bsor_plus = false;
                p.cycle = now;
                kept.push(p);
            } else {
                expired.push(p);
            }
        }
        self.pending = kept;
        expired
    }

    /// Record a failure in its context.
    pub fn reject(&mut self, p: Pending) {
        if self.rejected.len() == MAX_REJECTED {
            self.rejected.remove(0);
        }
        self.rejected.push((p.id, p.anchor));
    }

    /// At a satiation event: clear the cache (M8.4) and hand back the pending candidates that
    /// the event settles (`settles`: those pursued for the satiated drive), which succeeded;
    /// their failure memory is cleared too. Candidates pursued for another drive keep waiting:
    /// pain relief after a bump does not make the hunger-driven step into the wall a success.
    pub fn satiation(&mut self, settles: impl Fn(AssociationId) -> bool) -> Vec<Pending> {
        self.cache.clear();
        self.rejected.retain(|(id, _)| !settles(*id));
        self.ecb = EcbContent::Incoming;
        let (done, kept) = std::mem::take(&mut self.pending)
            .into_iter()
            .partition(|p| settles(p.id));
        self.pending = kept;
        done
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejection_is_local_to_its_context() {
        let mut t = ThreadingState::default();
        t.note_executed(AssociationId(7), 10, true, &[1.0, 0.0]);
        t.note_executed(AssociationId(7), 11, true, &[1.0, 0.0]);
        assert_eq!(t.pending.len(), 1, "one pending entry per candidate");
        assert!(t.take_expired(14, 5).is_empty());
        let expired = t.take_expired(15, 5);
        assert_eq!(expired.len(), 1);
        t.reject(expired.into_iter().next().unwrap());
        let mut here = Vec::new();
        t.rejected_here(&[1.0, 0.0], 0.9, &mut here);
        assert_eq!(here, vec![AssociationId(7)]);
        t.rejected_here(&[0.0, 1.0], 0.9, &mut here);
        assert!(here.is_empty(), "elsewhere it may be tried");
        // Leaving the context and coming back: the failure is still remembered.
        t.rejected_here(&[1.0, 0.0], 0.9, &mut here);
        assert_eq!(here, vec![AssociationId(7)]);
    }

    #[test]
    fn satiation_clears_cache_and_returns_pending() {
        let mut t = ThreadingState {
            cache: vec![(AssociationId(1), 0.5)],
            ..Default::default()
        };
        t.note_executed(AssociationId(1), 0, false, &[1.0]);
        t.reject(Pending {
            id: AssociationId(2),
            cycle: 0,
            partial: true,
            anchor: vec![1.0],
            bsor_plus: false,
            extended: false,
        });
        t.note_executed(AssociationId(3), 0, true, &[1.0]);
        // The event settles association 1 and 2's drive, not 3's.
        let ok = t.satiation(|id| id.0 < 3);
        assert_eq!(ok.len(), 1);
        assert_eq!(ok[0].id, AssociationId(1));
        assert!(t.cache.is_empty() && t.rejected.is_empty());
        assert_eq!(
            t.pending.len(),
            1,
            "a candidate pursued for another drive keeps waiting"
        );
        assert_eq!(t.pending[0].id, AssociationId(3));
    }
}
