// The one robust loop of cvomni (PoseLib style): RANSAC with MSAC scoring or LMEDS over an Estimator, with
// an adaptive iteration count, early rejection of bad hypotheses (Wald's sequential probability ratio test on
// points in random order, then scoring that stops as soon as the truncated cost exceeds the best one), PROSAC
// ordering when the correspondences are ranked by match quality, and local optimisation (LO-RANSAC) of every model
// that beats the best score so far before optimisation (so a model near the right solution is optimised even when a
// wrong one, already optimised, scores better than it does raw), unless its inliers are nearly all the best model's.
//
// An Estimator provides:
//   using Model = ...;
//   int numData() const;
//   int sampleSize() const;                                       // minimal sample
//   int generate(const int* sample, std::vector<Model>& models);  // appends the models of a minimal sample
//   double residual2(const Model& m, int i);                      // squared residual (threshold units),
//                                                                 // +inf when the model cannot map point i
//   void residuals2(const Model& m, int begin, int end, double* out); // optional: residual2 of the points
//                                                                 // begin..end-1, the same values (a batch,
//                                                                 // e.g. vectorised); the scoring uses it
//   bool polish(Model& m);                                        // called on a model of the last sample that
//                                                                 // passed the SPRT, before the full score:
//                                                                 // generate may give a cheap approximation,
//                                                                 // polish the exact model (false drops it)
//   bool refine(Model& m, std::vector<uchar>& inlier, double* score); // local optimisation from an inlier
//                                                                 // set; returns false when it did nothing.
//                                                                 // score non-null: the estimator may write
//                                                                 // the MSAC score of m and set inlier to its
//                                                                 // inliers (saves two passes over the data);
//                                                                 // it leaves score NaN otherwise
// New problems add an Estimator, not a loop.
#ifndef OMNI_SRC_ROBUST_ESTIMATOR_HPP
#define OMNI_SRC_ROBUST_ESTIMATOR_HPP

#include <opencv2/core.hpp>

#include "opencv2/omni/essential.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace cv {
namespace omni {
namespace detail {

/** The settings of one run of robustEstimate: a public RobustOptions as an estimator's stage uses it (the threshold in
the estimator's residual units), with the loop's own switches (SPRT, local optimisation, PROSAC's order). */
struct LoopSettings {
    OmniEstimationMethod method = OMNI_RANSAC; //!< OMNI_RANSAC (MSAC scoring) or OMNI_LMEDS
    double prob = 0.999;       //!< confidence of the adaptive iteration count
    double threshold = 1.0;    //!< inlier threshold (residual units, not squared)
    int maxIters = 10000;      //!< iteration limit
    uint64_t seed = 0;         //!< seed of the sampler
    bool sprt = true;          //!< early rejection of hypotheses by the SPRT (SprtTest); RANSAC only
    bool localOptimization = true;
    const int* order = nullptr; //!< PROSAC: data indices from the best match to the worst (null: uniform)
};

struct RobustStats {
    int iterations = 0;   //!< samples drawn
    int models = 0;       //!< hypotheses generated
    int sprtRejected = 0; //!< hypotheses rejected early by the SPRT
    int sprtChecked = 0;  //!< points the SPRT checked, over all hypotheses
    int bailedOut = 0;    //!< hypotheses whose scoring stopped early
    int localOptimizations = 0;
    double msLocalOptimization = 0; //!< wall time spent in local optimisation (ms)
    int numInliers = 0;
    double score = std::numeric_limits<double>::infinity();
};

/** Iterations so that, with inlier ratio w, an all-inlier sample whose model also passes the early rejection (with
probability pass) is drawn with probability prob: log(1 - prob) / log(1 - pass w^m). */
inline int adaptiveIterations(double w, int m, double pass, double prob, int maxIters)
{
    const double good = pass * std::pow(std::min(std::max(w, 0.0), 1.0), m);
    if (good <= 0)
        return maxIters;
    if (good >= 1)
        return 1;
    // log1p: for tiny w^m, log(1 - x) rounds to 0.
    const double k = std::log1p(-prob) / std::log1p(-good);
    if (!(k < maxIters))
        return maxIters;
    return std::max(1, static_cast<int>(std::ceil(k)));
}

/** Wald's sequential probability ratio test of a hypothesis (Matas and Chum, "Randomized RANSAC with Sequential
Probability Ratio Test", ICCV 2005). The points are checked one at a time; each one consistent with the model
(residual below the threshold) multiplies the likelihood ratio lambda by delta / epsilon, each other one by
(1 - delta) / (1 - epsilon), where epsilon is the probability that a point is consistent with a good model (the inlier
ratio) and delta that it is consistent with a bad one. The model is rejected when lambda exceeds A and passes on to the
full scoring when lambda falls below 1 / A (or every point has been checked).
Under a good model whose points are consistent with probability epsilon or more, lambda is a non-negative
supermartingale of mean at most 1, so it ever exceeds A with probability at most 1 / A (Ville's inequality) whatever
delta is: epsilon must not be overestimated, delta only sets how fast bad models go. The loop takes epsilon as a share
of the best model's inlier ratio (a minimal model is noisier than the optimised best) and delta from the points of the
models it rejected. */
class SprtTest {
public:
    static constexpr double kA = 100;              //!< rejection bound: a good model fails with probability <= 1 / A
    static constexpr double kEpsilonShare = 0.8;   //!< epsilon = this share of the best model's inlier ratio
    static constexpr double kEpsilonStart = 0.3;   //!< epsilon before any model is found, and its least value
    static constexpr double kDeltaStart = 0.05;    //!< delta before any model is rejected

    //! the probability that a good model passes (the loop's adaptive iteration count divides by it)
    static constexpr double passProbability() { return 1.0 - 1.0 / kA; }

    //! points handed to check at a time (the test still decides after each point: at most kBlock - 1 extra)
    static constexpr int kBlock = 4;

    /** check(idx, n, in) sets in[k] (k < n <= kBlock) when point idx[k] is consistent, n at a time so that the
    estimator can evaluate them side by side; order: a random permutation of the N points, checked cyclically from
    start. Returns true when the model passes. */
    template <class Check>
    bool run(const Check& check, const int* order, int N, int start, RobustStats& stats)
    {
        const double logA = std::log(kA);
        const double up = std::log((1 - delta_) / (1 - epsilon_)), down = std::log(delta_ / epsilon_);
        double logLambda = 0;
        int consistent = 0;
        int idx[kBlock];
        bool flags[kBlock];
        int have = 0, next = 0; // flags[next..have-1] are those of the next points
        for (int k = 0, j = start; k < N; ++k) {
            if (next == have) {
                have = std::min(kBlock, N - k);
                for (int b = 0; b < have; ++b, j = j + 1 < N ? j + 1 : 0)
                    idx[b] = order[j];
                check(idx, have, flags);
                next = 0;
            }
            const bool in = flags[next++];
            consistent += in;
            logLambda += in ? down : up;
            if (logLambda > logA) {
                stats.sprtChecked += k + 1;
                ++stats.sprtRejected;
                rejectedChecked_ += k + 1;
                rejectedConsistent_ += consistent;
                updateDelta();
                return false;
            }
            if (logLambda < -logA) {
                stats.sprtChecked += k + 1;
                return true;
            }
        }
        stats.sprtChecked += N;
        return true;
    }

    //! a new best model with this inlier ratio
    void setBestInlierRatio(double w)
    {
        epsilon_ = std::max(kEpsilonStart, std::min(kEpsilonShare * w, 0.99));
        updateDelta();
    }

private:
    void updateDelta()
    {
        // The consistent share of the points of rejected models (a smoothed mean: it starts at kDeltaStart), below
        // epsilon (the test needs delta < epsilon).
        const double prior = 20;
        delta_ = (rejectedConsistent_ + prior * kDeltaStart) / (rejectedChecked_ + prior);
        delta_ = std::min(std::max(delta_, 0.01), 0.5 * epsilon_);
    }

    double epsilon_ = kEpsilonStart, delta_ = kDeltaStart;
    double rejectedChecked_ = 0, rejectedConsistent_ = 0;
};

/** PROSAC sampler (Chum and Matas, CVPR 2005): draws from the n best-ranked points, n growing with the
iteration count so that after T_N draws the sampling is uniform over all N. Without an order: uniform. */
class Sampler {
public:
    Sampler(int N, int m, const int* order, uint64_t seed, int maxIters) : N_(N), m_(m), order_(order), rng_(seed)
    {
        if (order_) {
            // T_n: expected draws from the top n among T_N; T_m = T_N * prod_i (m - i) / (N - i).
            TN_ = std::max(maxIters, 1000);
            n_ = m_;
            Tn_ = TN_;
            for (int i = 0; i < m_; ++i)
                Tn_ *= static_cast<double>(m_ - i) / (N_ - i);
            TnPrime_ = 1;
        }
    }

    void draw(int* sample)
    {
        if (!order_) {
            uniform(sample, m_, N_);
            return;
        }
        ++t_;
        if (t_ > TnPrime_ && n_ < N_) {
            const double next = Tn_ * (n_ + 1) / (n_ + 1 - m_);
            TnPrime_ += std::max(1, static_cast<int>(std::ceil(next - Tn_)));
            Tn_ = next;
            ++n_;
        }
        if (TnPrime_ < t_ || n_ >= N_) {
            uniform(sample, m_, n_);
        } else {
            // m - 1 from the n - 1 best, and the n-th best.
            uniform(sample, m_ - 1, n_ - 1);
            sample[m_ - 1] = n_ - 1;
        }
        for (int k = 0; k < m_; ++k)
            sample[k] = order_[sample[k]];
    }

    int uniformIndex(int n) { return rng_.uniform(0, n); }
    //! size of the best-ranked set PROSAC currently samples from (N without an order)
    int sampleSetSize() const { return order_ ? n_ : N_; }

private:
    void uniform(int* sample, int m, int n)
    {
        for (int k = 0; k < m; ++k) {
            int v;
            bool dup;
            do {
                v = rng_.uniform(0, n);
                dup = false;
                for (int j = 0; j < k; ++j)
                    dup = dup || sample[j] == v;
            } while (dup);
            sample[k] = v;
        }
    }

    int N_, m_;
    const int* order_;
    RNG rng_;
    int t_ = 0, n_ = 0, TN_ = 0, TnPrime_ = 0;
    double Tn_ = 0;
};

/** residual2 of the points idx[0..n-1] into out: by the Estimator's batch residuals2At(model, idx, n, out) when it
has one (which must give the same values), else point by point; 0 as the last argument, as residuals2. */
template <class Estimator, class Model>
auto residuals2At(Estimator& est, const Model& model, const int* idx, int n, double* out, int)
    -> decltype(est.residuals2At(model, idx, n, out), void())
{
    est.residuals2At(model, idx, n, out);
}

template <class Estimator, class Model>
void residuals2At(Estimator& est, const Model& model, const int* idx, int n, double* out, long)
{
    for (int k = 0; k < n; ++k)
        out[k] = est.residual2(model, idx[k]);
}

/** residual2 of the points begin..end-1 into out: by the Estimator's batch residuals2(model, begin, end, out) when
it has one (which must give the same values, e.g. vectorised), else point by point. Call with 0 as the last
argument: the batch overload (int) is the better match when it exists, else the loop (long). */
template <class Estimator, class Model>
auto residuals2(Estimator& est, const Model& model, int begin, int end, double* out, int)
    -> decltype(est.residuals2(model, begin, end, out), void())
{
    est.residuals2(model, begin, end, out);
}

template <class Estimator, class Model>
void residuals2(Estimator& est, const Model& model, int begin, int end, double* out, long)
{
    for (int i = begin; i < end; ++i)
        out[i - begin] = est.residual2(model, i);
}

//! LO skips a model that adds fewer than 1 / kLoNovelShare of the best model's inlier count to its inliers.
constexpr int kLoNovelShare = 100;

//! Points per batch of residuals2 in the scoring: the early stop wastes at most this many residuals.
constexpr int kResidualBlock = 32;

/** Truncated (MSAC) cost of model over all data, stopping once it exceeds bound (returns +inf then). flags (N,
optional): the inlier flags, all N when the cost is finite. */
template <class Estimator>
double msacScore(Estimator& est, const typename Estimator::Model& model, double t2, double bound,
                 uchar* flags = nullptr)
{
    const int N = est.numData();
    double cost = 0;
    double r2[kResidualBlock];
    for (int begin = 0; begin < N; begin += kResidualBlock) {
        const int end = std::min(begin + kResidualBlock, N);
        residuals2(est, model, begin, end, r2, 0);
        for (int i = begin; i < end; ++i) {
            const double e2 = r2[i - begin];
            if (flags)
                flags[i] = e2 < t2 ? 1 : 0;
            cost += e2 < t2 ? e2 : t2;
            if (cost > bound)
                return std::numeric_limits<double>::infinity();
        }
    }
    return cost;
}

template <class Estimator>
void inlierMask(Estimator& est, const typename Estimator::Model& model, double t2, std::vector<uchar>& mask)
{
    const int N = est.numData();
    mask.resize(N);
    double r2[kResidualBlock];
    for (int begin = 0; begin < N; begin += kResidualBlock) {
        const int end = std::min(begin + kResidualBlock, N);
        residuals2(est, model, begin, end, r2, 0);
        for (int i = begin; i < end; ++i)
            mask[i] = r2[i - begin] < t2 ? 1 : 0;
    }
}

/** Least-median-of-squares score: the median squared residual. */
template <class Estimator>
double lmedsScore(Estimator& est, const typename Estimator::Model& model, std::vector<double>& buf)
{
    const int N = est.numData();
    buf.resize(N);
    residuals2(est, model, 0, N, buf.data(), 0);
    std::nth_element(buf.begin(), buf.begin() + N / 2, buf.end());
    return buf[N / 2];
}

/** One run of the robust loop (robustEstimate): the sampler and the SPRT, the best model so far (written to best)
with its score and inlier mask, and the adaptive iteration count that the best model sets. */
template <class Estimator>
class RobustLoop {
public:
    using Model = typename Estimator::Model;

    RobustLoop(Estimator& est, const LoopSettings& opt, Model& best)
        : est_(est), opt_(opt), best_(best), N_(est.numData()), m_(est.sampleSize()),
          lmeds_(opt.method == OMNI_LMEDS), t2_(opt.threshold * opt.threshold), sprt_(!lmeds_ && opt.sprt),
          pass_(sprt_ ? SprtTest::passProbability() : 1.0), sampler_(N_, m_, opt.order, opt.seed, opt.maxIters),
          sample_(m_), flags_(N_)
    {
        // The SPRT checks points in one random order, from a random start for every model (so that no few points
        // decide for all models).
        if (sprt_) {
            sprtOrder_.resize(N_);
            for (int i = 0; i < N_; ++i) {
                const int j = sampler_.uniformIndex(i + 1);
                sprtOrder_[i] = sprtOrder_[j];
                sprtOrder_[j] = i;
            }
        }
        // LMEDS starts from the assumption of 50 % outliers (as OpenCV); both then adapt to the inlier ratio of the
        // best model (for LMEDS: the points within 2.5 robust standard deviations).
        needed_ = lmeds_ ? adaptiveIterations(0.5, m_, 1.0, opt.prob, opt.maxIters) : opt.maxIters;
    }

    /** Draws samples until the adaptive count (or PROSAC's maximality) is met. True when a model was found: best,
    inliers (its inlier mask) and stats() are then those of the result. */
    bool run(std::vector<uchar>& inliers)
    {
        for (int iter = 0; iter < std::min(needed_, opt_.maxIters); ++iter) {
            if (prosacMaximal(iter))
                break;
            ++stats_.iterations;
            sampler_.draw(sample_.data());
            models_.clear();
            est_.generate(sample_.data(), models_);
            // Scoring stops above the best score, or with LO above the best score of a model before its LO.
            const double bound = opt_.localOptimization ? std::max(bestScore_, bestRawScore_) : bestScore_;
            for (Model& model : models_)
                consider(model, bound);
        }
        if (!found_)
            return false;
        if (lmeds_)
            inlierMask(est_, best_, lmedsT2(bestScore_), inliers);
        else
            inliers = mask_; // the flags of best (each new best leaves its flags in mask_)
        stats_.numInliers = static_cast<int>(std::count(inliers.begin(), inliers.end(), 1));
        stats_.score = bestScore_;
        return true;
    }

    const RobustStats& stats() const { return stats_; }

private:
    //! LMEDS's squared threshold from the median squared residual: 2.5 robust standard deviations.
    double lmedsT2(double medianScore) const
    {
        const double sigma = 2.5 * 1.4826 * (1 + 5.0 / std::max(N_ - m_, 1)) * std::sqrt(medianScore);
        return sigma * sigma * (1 + 1e-12) + 1e-300;
    }

    /** PROSAC's maximality: the count is also met when the best model's inlier ratio among the n best-ranked points
    (the set being sampled) makes an all-inlier sample from it likely enough. prefix_[n] counts them. */
    bool prosacMaximal(int iter) const
    {
        if (!(opt_.order && found_ && iter > 0))
            return false;
        const int n = sampler_.sampleSetSize();
        return n < N_ &&
               iter >= adaptiveIterations(static_cast<double>(prefix_[n]) / n, m_, pass_, opt_.prob, opt_.maxIters);
    }

    /** The score of a hypothesis: the LMEDS median, or the MSAC score with flags_ its inlier flags. False when the
    SPRT rejects it, polish drops it, or its MSAC scoring stops above bound. */
    bool scoreOf(Model& model, double bound, double& score)
    {
        if (lmeds_) {
            if (!est_.polish(model))
                return false;
            score = lmedsScore(est_, model, buf_);
            return true;
        }
        auto consistent = [&](const int* idx, int n, bool* in) {
            double r2[SprtTest::kBlock];
            residuals2At(est_, model, idx, n, r2, 0);
            for (int k = 0; k < n; ++k)
                in[k] = r2[k] < t2_;
        };
        if (sprt_ && !sprtTest_.run(consistent, sprtOrder_.data(), N_, sampler_.uniformIndex(N_), stats_))
            return false;
        if (!est_.polish(model))
            return false;
        score = msacScore(est_, model, t2_, bound, flags_.data());
        if (!std::isfinite(score)) {
            ++stats_.bailedOut;
            return false;
        }
        return true;
    }

    /** Whether LO runs on a model of this (raw) score. LO runs on every model that beats the best score before LO so
    far, not only the best after LO: a minimal model near the right solution may score worse than a locally optimised
    wrong one, and would otherwise never be optimised (150 points, 25 % outliers, 200 degrees: 9 of 400 runs ended
    more than 3 % off in a, with a worse score than the solution near the truth). Except a model whose inliers are
    (nearly) all inliers of the best already: its LO starts in the best's basin and returns there. Once the right
    model is found, each further all-inlier sample is such a model (on the 1000 points of perf_find_omni_essential
    they added 1 to 4 points to the best's 700, and their LO's three rounds ended within 1 % of its score); a wrong
    best and a model near the right solution differ by many. */
    bool loCandidate(double score)
    {
        bool candidate = opt_.localOptimization && score < bestRawScore_;
        if (candidate && found_ && !lmeds_) {
            int novel = 0; // the model's inliers (flags_: it was scored over every point) outside the best's
            for (int i = 0; i < N_; ++i)
                novel += flags_[i] & (mask_[i] ^ 1);
            if (novel * kLoNovelShare < bestCount_) {
                bestRawScore_ = score;
                candidate = false;
            }
        }
        return candidate;
    }

    /** LO-RANSAC: re-estimate from the inliers while the score improves (a few rounds at most). maskValid: work_
    holds the inlier flags (t2) of model already (from its scoring pass). Returns true when work_ holds the inlier
    flags (t2) of the final model (RANSAC only), which spares the caller a pass. */
    bool localOptimization(Model& model, double& score, bool maskValid)
    {
        for (int round = 0; round < 3; ++round) {
            if (!maskValid) {
                inlierMask(est_, model, lmeds_ ? lmedsT2(score) : t2_, work_);
                maskValid = true;
            }
            Model refined = model;
            next_ = work_;
            double s = std::numeric_limits<double>::quiet_NaN();
            if (!est_.refine(refined, next_, lmeds_ ? nullptr : &s))
                return !lmeds_;
            ++stats_.localOptimizations;
            const bool nextValid = !std::isnan(s);
            if (!nextValid)
                s = lmeds_ ? lmedsScore(est_, refined, buf_)
                           : msacScore(est_, refined, t2_, std::numeric_limits<double>::infinity());
            if (!(s < score))
                return !lmeds_;
            model = refined;
            score = s;
            maskValid = nextValid;
            if (maskValid)
                work_.swap(next_);
        }
        return maskValid && !lmeds_;
    }

    //! One hypothesis: scored, locally optimised when it is a candidate, and kept when it beats the best.
    void consider(Model& model, double bound)
    {
        ++stats_.models;
        double score;
        if (!scoreOf(model, bound, score))
            return;
        const bool lo = loCandidate(score);
        if (!(score < bestScore_) && !lo)
            return;
        // RANSAC: flags_ hold the inlier flags of model (its scoring visited every point).
        bool haveMask = !lmeds_;
        if (haveMask)
            work_.swap(flags_);
        flags_.resize(N_);
        if (lo) {
            bestRawScore_ = score;
            const int64 t0 = getTickCount();
            haveMask = localOptimization(model, score, haveMask);
            stats_.msLocalOptimization += 1e3 * static_cast<double>(getTickCount() - t0) / getTickFrequency();
        }
        if (!(score < bestScore_))
            return;
        acceptBest(model, score, haveMask);
    }

    /** model (score) becomes the best: its inlier mask (from work_ when haveMask), the adaptive count, the SPRT's
    inlier ratio and PROSAC's prefix counts follow it. */
    void acceptBest(const Model& model, double score, bool haveMask)
    {
        best_ = model;
        bestScore_ = score;
        found_ = true;
        if (haveMask)
            mask_.swap(work_);
        else
            inlierMask(est_, best_, lmeds_ ? lmedsT2(bestScore_) : t2_, mask_);
        const int count = static_cast<int>(std::count(mask_.begin(), mask_.end(), 1));
        bestCount_ = count;
        needed_ = std::min(needed_,
                           adaptiveIterations(static_cast<double>(count) / N_, m_, pass_, opt_.prob, opt_.maxIters));
        if (sprt_)
            sprtTest_.setBestInlierRatio(static_cast<double>(count) / N_);
        if (opt_.order) {
            prefix_.assign(N_ + 1, 0);
            for (int k = 0; k < N_; ++k)
                prefix_[k + 1] = prefix_[k] + mask_[opt_.order[k]];
        }
    }

    Estimator& est_;
    const LoopSettings& opt_;
    Model& best_;
    const int N_, m_;
    const bool lmeds_;
    const double t2_;
    const bool sprt_;
    const double pass_;
    Sampler sampler_;
    SprtTest sprtTest_;
    std::vector<int> sprtOrder_;
    std::vector<int> sample_;
    std::vector<Model> models_;
    std::vector<double> buf_;
    double bestScore_ = std::numeric_limits<double>::infinity();
    double bestRawScore_ = std::numeric_limits<double>::infinity(); // the best score of a model before its LO
    bool found_ = false;
    int bestCount_ = 0; // inliers of the best (mask_)
    int needed_ = 0;    // the adaptive iteration count
    std::vector<int> prefix_;
    std::vector<uchar> mask_, work_, next_, flags_;
    RobustStats stats_;
};

/** Runs the robust loop. On success (a model with at least sampleSize inliers) returns true, the best model
and its inlier mask (N flags). For LMEDS the inliers are those within 2.5 robust standard deviations
(1.4826 (1 + 5 / (N - m)) sqrt(median)), as in OpenCV; the threshold is not used. */
template <class Estimator>
bool robustEstimate(Estimator& est, const LoopSettings& opt, typename Estimator::Model& best,
                    std::vector<uchar>& inliers, RobustStats* statsOut = nullptr)
{
    const int m = est.sampleSize();
    if (est.numData() < m)
        return false;
    RobustLoop<Estimator> loop(est, opt, best);
    if (!loop.run(inliers))
        return false;
    if (statsOut)
        *statsOut = loop.stats();
    return loop.stats().numInliers >= m;
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
