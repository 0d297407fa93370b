// nuScenes detection metrics over a whole data set (nuscenes-devkit
// python-sdk/nuscenes/eval/detection/: algo.py accumulate, calc_ap, calc_tp;
// data_classes.py DetectionMetrics; evaluate.py; common/loaders.py
// filter_eval_boxes), overall and per scene, shardable with exact merging.
//
// Per sample, boxes whose centre is at the class range or farther from the
// ego position (ground plane) and ground-truth boxes with num_pts == 0 are
// dropped. Per class and distance threshold, predictions are matched greedily
// in descending score to the nearest (centre distance on the ground plane)
// unmatched ground truth of their sample and class, a match when nearer than
// the threshold; the first of equally near boxes wins. The devkit ranks equal
// scores by descending position in its list of all predictions, i.e. the
// later sample of the results file first, within a sample the later box
// first; detection_sample::order carries the sample's position.
//
// Matching never crosses samples, so the matching of each sample is decided
// when it is added; what the curves need is kept per class: one record per
// prediction (score, position, scene, which thresholds matched it, its TP
// errors at dist_th_tp) and the ground-truth counts per scene. Shards add
// their records and counts: merging is exact and order-free, the figures of
// a merge equal those of one pass. Figures (evaluate):
// - precision and confidence at 101 recalls 0, 0.01, …, 1 (np.interp of the
//   cumulative curve, 0 beyond the largest recall), AP = mean over recalls
//   above min_recall of max(precision − min_precision, 0) / (1 − min_precision);
//   a class without ground truth or without any match has AP 0 and TP errors 1;
// - TP errors at dist_th_tp: the running mean of each error over the matches
//   (NaN values skipped; all NaN gives 1), resampled at the 101 confidences,
//   averaged from above min_recall to the largest recall reached (1 when that
//   is not above min_recall); NaN where the class does not define the error;
// - mAP = mean over classes of the mean over thresholds; per error the
//   nanmean over classes; TP score = max(0, 1 − error) (0 for NaN);
//   NDS = (w · mAP + Σ TP scores) / (w + 5).
// A partition without samples has NaN figures (our choice: the devkit, run
// on no samples, would report mAP 0).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sphereocc/metrics/detail/np_interp.hpp"
#include "sphereocc/metrics/detection_box.hpp"
#include "sphereocc/metrics/detection_config.hpp"
#include "sphereocc/taxonomy/scene_taxonomy.hpp"

namespace sphereocc {

// One prediction after matching.
struct detection_record {
  double score;
  std::int64_t order;    // of its sample
  std::int32_t index;    // in its sample's predictions
  std::uint8_t scene;    // 0 = none, else the fine scene 1..13
  std::uint8_t matched;  // bit t: a true positive at dist_ths[t]
  // TP errors at dist_th_tp in tp_error order (ATE, ASE, AOE, AVE, AAE);
  // NaN when unmatched there, AVE NaN for unknown velocities, AAE NaN for a
  // ground truth without attribute.
  std::array<double, num_tp_errors> errors;

  bool operator==(const detection_record& o) const {
    auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
    for (int e = 0; e < num_tp_errors; ++e)
      if (!same(errors[e], o.errors[e])) return false;
    return score == o.score && order == o.order && index == o.index && scene == o.scene && matched == o.matched;
  }
};

inline constexpr std::size_t detection_scene_slots = num_scenes + 1;  // 0 = no scene

struct detection_class_counts {
  std::array<std::int64_t, detection_scene_slots> gt{};  // evaluated ground-truth boxes per scene slot
  std::vector<detection_record> records;                 // ascending (order, index)
  bool operator==(const detection_class_counts&) const = default;
};

// The accumulator's state: what the figures are computed from.
struct detection_counts {
  std::vector<std::int64_t> orders;  // of the samples added, ascending
  std::array<std::int64_t, detection_scene_slots> frames{};
  std::vector<detection_class_counts> classes;
  bool operator==(const detection_counts&) const = default;
};

struct detection_class_figures {
  std::vector<double> ap;                       // per distance threshold
  std::array<double, num_tp_errors> tp_errors;  // at dist_th_tp; NaN where undefined
};

struct detection_figures {
  std::int64_t frames = 0;
  std::vector<detection_class_figures> classes;
  double mean_ap = 0, nds = 0;
  std::array<double, num_tp_errors> tp_errors{}, tp_scores{};
};

struct named_detection_figures {
  std::string name;
  detection_figures figures;
};

// Figures of the whole set and of every scene partition.
struct detection_report {
  detection_figures overall;
  std::vector<named_detection_figures> categories;  // the 5 major categories
  std::vector<named_detection_figures> scenes;      // the 13 fine scenes
};

namespace detail {

// Returns: Python's round(x) (halves to even), as the devkit rounds 100 · min_recall.
inline std::ptrdiff_t python_round(double x) { return static_cast<std::ptrdiff_t>(std::nearbyint(x)); }

// The precision, confidence and TP-error curves at the 101 recalls of one
// class and threshold (the devkit's DetectionMetricData).
struct detection_curves {
  std::vector<double> precision, confidence;
  std::array<std::vector<double>, num_tp_errors> errors;
};

inline constexpr std::size_t recall_points = 101;

inline detection_curves no_predictions() {
  detection_curves c{std::vector<double>(recall_points, 0.0), std::vector<double>(recall_points, 0.0), {}};
  for (auto& e : c.errors) e.assign(recall_points, 1.0);
  return c;
}

// Returns: the devkit's accumulate for the records (in rank order) of one
// class: `matched(r)` says whether record r is a true positive; with
// `with_errors`, the TP-error curves too.
template <class Matched>
detection_curves curves(const std::vector<const detection_record*>& ranked, std::int64_t npos, Matched matched,
                        bool with_errors) {
  if (npos == 0) return no_predictions();
  const std::size_t n = ranked.size();
  std::vector<double> rec(n), prec(n), conf(n), match_conf;
  std::array<std::vector<double>, num_tp_errors> match_err;
  double tp = 0, fp = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const detection_record& r = *ranked[i];
    if (matched(r)) {
      tp += 1;
      if (with_errors) {
        match_conf.push_back(r.score);
        for (int e = 0; e < num_tp_errors; ++e) match_err[e].push_back(r.errors[e]);
      }
    } else {
      fp += 1;
    }
    prec[i] = tp / (fp + tp);
    rec[i] = tp / static_cast<double>(npos);
    conf[i] = r.score;
  }
  if (tp == 0) return no_predictions();
  static const std::vector<double> recalls = unit_linspace(recall_points);
  detection_curves c;
  c.precision.resize(recall_points);
  c.confidence.resize(recall_points);
  for (std::size_t k = 0; k < recall_points; ++k) {
    c.precision[k] = np_interp(recalls[k], rec, prec, prec[0], 0.0);
    c.confidence[k] = np_interp(recalls[k], rec, conf, conf[0], 0.0);
  }
  if (!with_errors) return c;
  // np.interp(conf[::-1], match_conf[::-1], cummean(err)[::-1])[::-1]
  std::reverse(match_conf.begin(), match_conf.end());
  for (int e = 0; e < num_tp_errors; ++e) {
    std::vector<double> mean = cummean(match_err[e]);
    std::reverse(mean.begin(), mean.end());
    c.errors[e].resize(recall_points);
    for (std::size_t k = 0; k < recall_points; ++k)
      c.errors[e][k] = np_interp(c.confidence[k], match_conf, mean, mean.front(), mean.back());
  }
  return c;
}

// Returns: the devkit's calc_ap.
inline double average_precision(const detection_curves& c, const detection_config& cfg) {
  const std::size_t first = static_cast<std::size_t>(python_round(100 * cfg.min_recall) + 1);
  if (first >= recall_points) return std::numeric_limits<double>::quiet_NaN();  // np.mean of nothing
  double sum = 0;
  for (std::size_t k = first; k < recall_points; ++k) sum += std::max(c.precision[k] - cfg.min_precision, 0.0);
  return sum / static_cast<double>(recall_points - first) / (1.0 - cfg.min_precision);
}

// Returns: the devkit's calc_tp for one error.
inline double tp_error_mean(const detection_curves& c, const detection_config& cfg, int e) {
  const std::ptrdiff_t first = python_round(100 * cfg.min_recall) + 1;
  std::ptrdiff_t last = 0;  // the last recall with a nonzero confidence (max_recall_ind)
  for (std::size_t k = 0; k < recall_points; ++k)
    if (c.confidence[k] != 0) last = static_cast<std::ptrdiff_t>(k);
  if (last < first) return 1.0;
  double sum = 0;
  for (std::ptrdiff_t k = first; k <= last; ++k) sum += c.errors[e][static_cast<std::size_t>(k)];
  return sum / static_cast<double>(last - first + 1);
}

// Returns: np.nanmean (NaN when every value is NaN).
template <class Range>
double nanmean(const Range& values) {
  double sum = 0;
  std::size_t n = 0;
  for (const double v : values)
    if (!std::isnan(v)) sum += v, ++n;
  return n ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace detail

class detection_accumulator {
 public:
  // Throws std::invalid_argument for an invalid configuration (validate).
  explicit detection_accumulator(detection_config config) : config_(std::move(config)) {
    validate(config_);
    counts_.classes.resize(config_.classes.size());
  }

  // Restores a saved state. Throws std::invalid_argument when the counts do
  // not fit the configuration (records of unknown thresholds, scenes or
  // samples, orders or records not ascending and distinct, negative counts).
  detection_accumulator(detection_config config, detection_counts counts) : detection_accumulator(std::move(config)) {
    check_counts(counts);
    counts_ = std::move(counts);
  }

  const detection_config& config() const { return config_; }
  const detection_counts& counts() const { return counts_; }
  std::int64_t frames() const { return std::accumulate(counts_.frames.begin(), counts_.frames.end(), std::int64_t{0}); }

  // Matches one sample's predictions to its ground truth and keeps the records.
  // Throws std::invalid_argument naming the box and the problem, the
  // accumulator unchanged, for: a label or attribute outside the
  // configuration; a centre, yaw or score that is NaN or infinite; an extent
  // that is not positive and finite (NaN, 0, negative); an infinite velocity
  // (NaN is "unknown"); more than max_boxes_per_sample predictions; a scene
  // outside 1..13; a non-finite ego position; an order already added.
  void add(const detection_sample& s) {
    check_sample(s);
    const std::size_t tp_index = config_.tp_threshold_index();
    const std::size_t slot = s.scene ? static_cast<std::size_t>(*s.scene) : 0;
    const auto kept = [&](const detection_box& b) {
      return ego_distance(b, s.ego_translation) < config_.classes[static_cast<std::size_t>(b.label)].range &&
             b.num_pts != 0;
    };
    std::vector<detection_class_counts> added(config_.classes.size());
    for (std::size_t c = 0; c < config_.classes.size(); ++c) {
      std::vector<std::size_t> gt, pred;
      for (std::size_t g = 0; g < s.gt.size(); ++g)
        if (s.gt[g].label == static_cast<int>(c) && kept(s.gt[g])) gt.push_back(g);
      for (std::size_t p = 0; p < s.pred.size(); ++p)
        if (s.pred[p].label == static_cast<int>(c) && kept(s.pred[p])) pred.push_back(p);
      added[c].gt[slot] = static_cast<std::int64_t>(gt.size());
      // Descending score, equal scores the later box first (the devkit's sort of (score, index) pairs, reversed).
      std::sort(pred.begin(), pred.end(), [&](std::size_t a, std::size_t b) {
        return s.pred[a].score != s.pred[b].score ? s.pred[a].score > s.pred[b].score : a > b;
      });
      auto& records = added[c].records;
      for (const std::size_t p : pred) {
        detection_record r{
            s.pred[p].score, s.order, static_cast<std::int32_t>(p), static_cast<std::uint8_t>(slot), 0, {}};
        r.errors.fill(std::numeric_limits<double>::quiet_NaN());
        records.push_back(r);
      }
      for (std::size_t t = 0; t < config_.dist_ths.size(); ++t) {
        std::vector<bool> taken(gt.size(), false);
        for (std::size_t i = 0; i < pred.size(); ++i) {
          const detection_box& pb = s.pred[pred[i]];
          double nearest = std::numeric_limits<double>::infinity();
          std::size_t match = gt.size();
          for (std::size_t j = 0; j < gt.size(); ++j) {
            if (taken[j]) continue;
            const double d = center_distance(s.gt[gt[j]], pb);
            if (d < nearest) nearest = d, match = j;
          }
          if (!(nearest < config_.dist_ths[t])) continue;
          taken[match] = true;
          records[i].matched |= static_cast<std::uint8_t>(1u << t);
          if (t == tp_index) records[i].errors = tp_errors(s.gt[gt[match]], pb, config_.classes[c]);
        }
      }
    }
    counts_.orders.insert(std::upper_bound(counts_.orders.begin(), counts_.orders.end(), s.order), s.order);
    ++counts_.frames[slot];
    for (std::size_t c = 0; c < added.size(); ++c) {
      counts_.classes[c].gt[slot] += added[c].gt[slot];
      auto& rs = added[c].records;
      std::sort(rs.begin(), rs.end(), position_less);
      auto& into = counts_.classes[c].records;
      into.insert(
          std::upper_bound(into.begin(), into.end(), rs.empty() ? detection_record{} : rs.front(), position_less),
          rs.begin(), rs.end());
    }
  }

  // Adds the samples of another accumulator (a shard).
  // Throws std::invalid_argument, this unchanged, when the configurations
  // differ or a sample order is in both.
  void merge(const detection_accumulator& other) {
    if (!(other.config_ == config_))
      throw std::invalid_argument("detection_accumulator::merge: different configurations");
    std::vector<std::int64_t> orders;
    std::merge(counts_.orders.begin(), counts_.orders.end(), other.counts_.orders.begin(), other.counts_.orders.end(),
               std::back_inserter(orders));
    if (std::adjacent_find(orders.begin(), orders.end()) != orders.end())
      throw std::invalid_argument("detection_accumulator::merge: sample order " +
                                  std::to_string(*std::adjacent_find(orders.begin(), orders.end())) + " is in both");
    counts_.orders = std::move(orders);
    for (std::size_t s = 0; s < detection_scene_slots; ++s) counts_.frames[s] += other.counts_.frames[s];
    for (std::size_t c = 0; c < counts_.classes.size(); ++c) {
      auto& mine = counts_.classes[c];
      const auto& theirs = other.counts_.classes[c];
      for (std::size_t s = 0; s < detection_scene_slots; ++s) mine.gt[s] += theirs.gt[s];
      const auto middle = static_cast<std::ptrdiff_t>(mine.records.size());
      mine.records.insert(mine.records.end(), theirs.records.begin(), theirs.records.end());
      std::inplace_merge(mine.records.begin(), mine.records.begin() + middle, mine.records.end(), position_less);
    }
  }

  // Returns: the figures overall, per major scene category and per fine scene.
  detection_report evaluate() const {
    std::vector<std::vector<const detection_record*>> ranked(counts_.classes.size());
    for (std::size_t c = 0; c < ranked.size(); ++c) {
      for (const auto& r : counts_.classes[c].records) ranked[c].push_back(&r);
      std::sort(ranked[c].begin(), ranked[c].end(), [](const detection_record* a, const detection_record* b) {
        if (a->score != b->score) return a->score > b->score;
        if (a->order != b->order) return a->order > b->order;
        return a->index > b->index;
      });
    }
    std::array<bool, detection_scene_slots> all;
    all.fill(true);
    detection_report out{figures(ranked, all), {}, {}};
    for (const auto& category : scene_categories) {
      std::array<bool, detection_scene_slots> in{};
      for (const auto& s : scenes) in[static_cast<std::size_t>(s.id)] = s.category == category.id;
      out.categories.push_back({std::string(category.name), figures(ranked, in)});
    }
    for (const auto& s : scenes) {
      std::array<bool, detection_scene_slots> in{};
      in[static_cast<std::size_t>(s.id)] = true;
      out.scenes.push_back({std::string(s.name), figures(ranked, in)});
    }
    return out;
  }

 private:
  // Records are kept in (order, index) order, so the state depends only on the samples added.
  static bool position_less(const detection_record& a, const detection_record& b) {
    return a.order != b.order ? a.order < b.order : a.index < b.index;
  }

  std::array<double, num_tp_errors> tp_errors(const detection_box& gt, const detection_box& pred,
                                              const detection_class& k) const {
    return {center_distance(gt, pred), 1 - scale_iou(gt, pred), yaw_diff(gt, pred, k.orientation_period),
            velocity_l2(gt, pred), 1 - attribute_accuracy(gt, pred)};
  }

  // The figures of the samples whose scene slot is in `in`.
  detection_figures figures(const std::vector<std::vector<const detection_record*>>& ranked,
                            const std::array<bool, detection_scene_slots>& in) const {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    detection_figures f;
    for (std::size_t s = 0; s < detection_scene_slots; ++s)
      if (in[s]) f.frames += counts_.frames[s];
    const std::size_t tp_index = config_.tp_threshold_index();
    double ap_sum = 0;
    for (std::size_t c = 0; c < ranked.size(); ++c) {
      std::int64_t npos = 0;
      for (std::size_t s = 0; s < detection_scene_slots; ++s)
        if (in[s]) npos += counts_.classes[c].gt[s];
      std::vector<const detection_record*> part;
      for (const auto* r : ranked[c])
        if (in[r->scene]) part.push_back(r);
      detection_class_figures cf;
      for (std::size_t t = 0; t < config_.dist_ths.size(); ++t) {
        const auto bit = static_cast<std::uint8_t>(1u << t);
        const auto cv = detail::curves(
            part, npos, [bit](const detection_record& r) { return (r.matched & bit) != 0; }, t == tp_index);
        cf.ap.push_back(detail::average_precision(cv, config_));
        if (t == tp_index)
          for (int e = 0; e < num_tp_errors; ++e)
            cf.tp_errors[e] =
                config_.classes[c].defines(static_cast<tp_error>(e)) ? detail::tp_error_mean(cv, config_, e) : nan;
      }
      double mean = 0;
      for (const double a : cf.ap) mean += a;
      ap_sum += mean / static_cast<double>(cf.ap.size());
      f.classes.push_back(std::move(cf));
    }
    f.mean_ap = ap_sum / static_cast<double>(ranked.size());
    double score_sum = 0;
    for (int e = 0; e < num_tp_errors; ++e) {
      std::vector<double> per_class;
      per_class.reserve(f.classes.size());
      for (const auto& cf : f.classes) per_class.push_back(cf.tp_errors[e]);
      f.tp_errors[e] = detail::nanmean(per_class);
      const double score = 1.0 - f.tp_errors[e];
      f.tp_scores[e] = score > 0.0 ? score : 0.0;  // Python's max(0.0, score): NaN gives 0
      score_sum += f.tp_scores[e];
    }
    f.nds = (config_.mean_ap_weight * f.mean_ap + score_sum) / (config_.mean_ap_weight + num_tp_errors);
    if (f.frames == 0) {
      f.mean_ap = f.nds = nan;
      f.tp_errors.fill(nan);
      f.tp_scores.fill(nan);
      for (auto& cf : f.classes) {
        std::fill(cf.ap.begin(), cf.ap.end(), nan);
        cf.tp_errors.fill(nan);
      }
    }
    return f;
  }

  void check_sample(const detection_sample& s) const {
    auto fail = [&](const std::string& what) {
      throw std::invalid_argument("detection sample " + std::to_string(s.order) + ": " + what);
    };
    auto check_box = [&](const detection_box& b, const char* kind, std::size_t i) {
      auto bad = [&](const std::string& what) { fail(std::string(kind) + " " + std::to_string(i) + ": " + what); };
      if (b.label < 0 || b.label >= static_cast<int>(config_.classes.size()))
        bad("label " + std::to_string(b.label) + " is not a class of " + config_.name);
      if (b.attribute < -1 || b.attribute >= static_cast<int>(config_.attribute_names.size()))
        bad("attribute " + std::to_string(b.attribute) + " is not an attribute of " + config_.name);
      for (const double x : b.translation)
        if (!std::isfinite(x)) bad("the centre is not finite");
      for (const double x : b.size)
        if (!(std::isfinite(x) && x > 0)) bad("an extent is not positive and finite");
      if (!std::isfinite(b.yaw)) bad("the yaw is not finite");
      for (const double v : b.velocity)
        if (std::isinf(v)) bad("the velocity is infinite");
      if (!std::isfinite(b.score)) bad("the score is not finite");
    };
    for (std::size_t i = 0; i < s.gt.size(); ++i) check_box(s.gt[i], "ground-truth box", i);
    for (std::size_t i = 0; i < s.pred.size(); ++i) check_box(s.pred[i], "prediction", i);
    if (s.pred.size() > static_cast<std::size_t>(config_.max_boxes_per_sample))
      fail(std::to_string(s.pred.size()) + " predictions, more than " + std::to_string(config_.max_boxes_per_sample));
    if (s.scene && (*s.scene < 1 || *s.scene > num_scenes)) fail("scene " + std::to_string(*s.scene) + " is not 1..13");
    for (const double x : s.ego_translation)
      if (!std::isfinite(x)) fail("the ego position is not finite");
    if (std::binary_search(counts_.orders.begin(), counts_.orders.end(), s.order)) fail("this order was already added");
  }

  void check_counts(const detection_counts& c) const {
    auto fail = [](const std::string& what) { throw std::invalid_argument("detection counts: " + what); };
    if (c.classes.size() != config_.classes.size()) fail("another number of classes");
    for (std::size_t i = 1; i < c.orders.size(); ++i)
      if (!(c.orders[i - 1] < c.orders[i])) fail("sample orders are not ascending and distinct");
    std::int64_t frames = 0;
    for (const auto n : c.frames) {
      if (n < 0) fail("a negative frame count");
      frames += n;
    }
    if (frames != static_cast<std::int64_t>(c.orders.size())) fail("frame counts differ from the number of samples");
    const auto thresholds = static_cast<unsigned>((1u << config_.dist_ths.size()) - 1);
    for (const auto& k : c.classes) {
      for (const auto n : k.gt)
        if (n < 0) fail("a negative ground-truth count");
      for (std::size_t i = 1; i < k.records.size(); ++i)
        if (!position_less(k.records[i - 1], k.records[i])) fail("records are not in ascending (order, index)");
      for (const auto& r : k.records) {
        if (r.scene >= detection_scene_slots || (r.matched & ~thresholds) != 0 || !std::isfinite(r.score) ||
            !std::binary_search(c.orders.begin(), c.orders.end(), r.order) || r.index < 0)
          fail("a record of another sample, scene or threshold");
      }
    }
  }

  detection_config config_;
  detection_counts counts_;
};

}  // namespace sphereocc
