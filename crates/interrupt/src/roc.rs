//! ROC analysis of scores against binary labels (1 = unstable = positive).

/// AUROC: the probability that a random positive scores above a random negative (ties count
/// one half), by ranking. `NaN` without both classes.
pub fn auroc(labels: &[bool], scores: &[f32]) -> f64 {
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&a, &b| scores[a].total_cmp(&scores[b]));
    let mut rank_sum = 0.0;
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && scores[order[j + 1]].total_cmp(&scores[order[i]]).is_eq() {
            j += 1;
        }
        let mid_rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            if labels[k] {
                rank_sum += mid_rank;
            }
        }
        i = j + 1;
    }
    let positives = labels.iter().filter(|&&l| l).count() as f64;
    let negatives = labels.len() as f64 - positives;
    if positives == 0.0 || negatives == 0.0 {
        return f64::NAN;
    }
    (rank_sum - positives * (positives + 1.0) / 2.0) / (positives * negatives)
}

/// One point of a ROC curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RocPoint {
    /// Scores at or above this are positive.
    pub threshold: f32,
    /// True-positive rate.
    pub tpr: f64,
    /// False-positive rate.
    pub fpr: f64,
}

/// The ROC curve, thresholds from high to low (one point per distinct score, plus (0, 0)).
pub fn roc_curve(labels: &[bool], scores: &[f32]) -> Vec<RocPoint> {
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]));
    let positives = labels.iter().filter(|&&l| l).count().max(1) as f64;
    let negatives = (labels.len() - labels.iter().filter(|&&l| l).count()).max(1) as f64;
    let mut points = vec![RocPoint {
        threshold: f32::INFINITY,
        tpr: 0.0,
        fpr: 0.0,
    }];
    let (mut tp, mut fp) = (0.0, 0.0);
    let mut i = 0;
    while i < order.len() {
        let threshold = scores[order[i]];
        // `total_cmp` equality, so a NaN score cannot stall the loop.
        while i < order.len() && scores[order[i]].total_cmp(&threshold).is_eq() {
            if labels[order[i]] {
                tp += 1.0;
            } else {
                fp += 1.0;
            }
            i += 1;
        }
        points.push(RocPoint {
            threshold,
            tpr: tp / positives,
            fpr: fp / negatives,
        });
    }
    points
}

/// The highest threshold whose true-positive rate exceeds `min_tpr` (the paper: 0.99), with
/// the false-positive rate it costs.
pub fn threshold_for_tpr(labels: &[bool], scores: &[f32], min_tpr: f64) -> Option<RocPoint> {
    roc_curve(labels, scores)
        .into_iter()
        .find(|p| p.tpr > min_tpr)
}

/// The true- and false-positive rates of flagging every score at or above `threshold` (the
/// shares of unstable and of stable examples a gate at that threshold defers; 0 for a class
/// with no examples).
pub fn rates_at(labels: &[bool], scores: &[f32], threshold: f32) -> RocPoint {
    let (mut positives, mut negatives, mut tp, mut fp) = (0usize, 0usize, 0usize, 0usize);
    for (&label, &score) in labels.iter().zip(scores) {
        let flagged = usize::from(score >= threshold);
        if label {
            positives += 1;
            tp += flagged;
        } else {
            negatives += 1;
            fp += flagged;
        }
    }
    RocPoint {
        threshold,
        tpr: tp as f64 / positives.max(1) as f64,
        fpr: fp as f64 / negatives.max(1) as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Positives scored 0.9, 0.4; negatives 0.8, 0.1: pairs (0.9>0.8, 0.9>0.1, 0.4<0.8,
    /// 0.4>0.1) give 3 of 4 = 0.75.
    #[test]
    fn auroc_matches_pair_counting() {
        let labels = [true, true, false, false];
        let scores = [0.9, 0.4, 0.8, 0.1];
        assert!((auroc(&labels, &scores) - 0.75).abs() < 1e-12);
        assert!(
            (auroc(&[true, false], &[0.5, 0.5]) - 0.5).abs() < 1e-12,
            "ties count half"
        );
        let t = threshold_for_tpr(&labels, &scores, 0.99).expect("a threshold");
        assert_eq!(t.threshold, 0.4);
        assert!((t.fpr - 0.5).abs() < 1e-12);
        assert_eq!(
            rates_at(&labels, &scores, 0.4),
            t,
            "the curve's point at its threshold"
        );
        let strict = rates_at(&labels, &scores, 0.85);
        assert_eq!((strict.tpr, strict.fpr), (0.5, 0.0));
    }
}
