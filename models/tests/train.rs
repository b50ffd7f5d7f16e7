//! Contrastive training on the core's clustered synthetic agent: a round lowers the InfoNCE
//! loss and raises the query–positive similarity of temporal pairs, deterministically for a
//! seed; the trained weights survive a save/load round trip.

use xmmm_core::association::AssociationId;
use xmmm_core::synthetic::clustered_agent;
use xmmm_models::{AssociationEncoder, Corpus, EncoderConfig, TrainConfig};

fn corpus(n: usize) -> Corpus {
    let (agent, _) = clustered_agent(n, 16, 6, 4);
    let db = agent.associations();
    let view = agent.view();
    let mut c = Corpus::new(db.width(), 2 * db.drive_count());
    for j in 0..db.len() {
        let id = AssociationId(j as u32);
        c.push(
            db.anchor(id),
            db.actions_raw()[j],
            db.emotions(id),
            db.autonomic(id),
            view.impact(id),
            db.prime_drive(id),
            db.created(id),
        );
    }
    c
}

#[test]
fn training_lowers_the_loss_and_pulls_positives_together() {
    let corpus = corpus(2000);
    let config = EncoderConfig {
        seed: 1,
        ..EncoderConfig::new(corpus.width(), corpus.emotion_width())
    };
    let train = TrainConfig {
        steps: 60,
        batch: 128,
        // Mostly temporal positives: in this corpus consecutive associations come from
        // different clusters, so only the temporal pairs measure the pull.
        self_positive: 0.1,
        seed: 3,
        ..TrainConfig::default()
    };
    let mut enc = AssociationEncoder::new(config).unwrap();
    let r = enc.train(&corpus, &train).unwrap();
    eprintln!("{r:?}");
    assert!(
        r.temporal_pairs > 50,
        "the corpus has temporal pairs: {}",
        r.temporal_pairs
    );
    assert!(
        r.last_loss < 0.8 * r.first_loss,
        "loss {} -> {}",
        r.first_loss,
        r.last_loss
    );
    assert!(
        r.positive_after > r.positive_before + 0.03,
        "positive similarity {} -> {}",
        r.positive_before,
        r.positive_after
    );
    assert!(
        r.positive_after - r.negative_after > r.positive_before - r.negative_before,
        "positives separate from other-outcome negatives"
    );

    // Deterministic for a seed.
    let mut again = AssociationEncoder::new(config).unwrap();
    let r2 = again.train(&corpus, &train).unwrap();
    assert_eq!(r, r2);
    assert_eq!(enc.freeze().unwrap(), again.freeze().unwrap());

    // The trained weights round-trip through bytes.
    let back = AssociationEncoder::from_bytes(&enc.to_bytes().unwrap()).unwrap();
    assert_eq!(
        back.encode_corpus(&corpus).unwrap(),
        enc.encode_corpus(&corpus).unwrap()
    );
}

#[test]
fn a_corpus_of_the_wrong_width_is_a_typed_error() {
    let corpus = corpus(50);
    let mut enc = AssociationEncoder::new(EncoderConfig::new(corpus.width() + 1, corpus.emotion_width())).unwrap();
    assert!(enc.train(&corpus, &TrainConfig::default()).is_err());
    assert!(enc.encode_corpus(&corpus).is_err());
}
