// The paper's path (§4–5): pair votes of one model into the orientation Hough space, its peaks, and
// the position clusters of each peak as detections (high peaks) and possible objects (low peaks).
#include "binpick/core/timing.hpp"
#include "hough.hpp"
#include "possible.hpp"
#include "stages.hpp"

#include <set>
#include <utility>

namespace binpick::recognition::detail {

namespace {

// The clusters of one peak as hypotheses.
void peak_hypotheses(Frame& f, int m, const Peak& peak, const std::vector<Vote>& votes, std::vector<Hypothesis>& detected,
                     std::vector<Hypothesis>& possible) {
  const RecognitionParams& params = f.params;
  RecognitionStats& st = f.stats;
  auto t0 = SteadyClock::now();
  const double radius = peak.high ? params.cluster_radius : params.conflict_tolerance;
  const auto clusters = cluster_positions(peak, votes, f.object(m), f.features, radius, f.slack);
  if (!clusters.empty()) st.invalid_vote_lines += clusters.front().invalid_votes;
  auto make = [&](const PositionCluster& c) {
    Hypothesis h;
    h.model = m;
    h.X_CO.linear() = c.R_CO;
    h.X_CO.translation() = c.t_CO;
    h.peak_votes = peak.height();
    h.support = static_cast<int>(c.votes.size());
    h.features = features_of(c.votes, votes);
    return h;
  };
  // Beyond the paper: with a depth image, a low peak of a few votes (an object showing only a
  // cylinder and parallel faces cannot give more) is also tried as a detection, which then must
  // pass a stricter verification; it stays a possible object as well.
  const bool try_low = !peak.high && f.use_depth() && peak.height() >= params.low_peaks.min_votes;
  if (peak.high || try_low) {
    for (const auto& c : clusters) {
      Hypothesis h = make(c);
      h.low = !peak.high;
      // A position left free along a line is placed where the image confirms most surface;
      // verification then decides. Without an image, one vote alone is not a detection but a
      // possible object.
      if (f.use_depth() && !c.determined) h.X_CO.translation() = place_on_line(f, h, c);
      if (h.support < 2 && peak.high) {
        Hypothesis p = make(c);
        p.positions = representative_positions(c, params.possible_interval);
        possible.push_back(std::move(p));
      }
      f.record_one("pair clusters", h);
      if (f.use_depth() && f.scorer->clearly_wrong(f.scorer->coarse(h))) {
        ++st.rejected_by_verify;
        continue;
      }
      if (h.support >= 2 || f.use_depth()) detected.push_back(std::move(h));
    }
    st.positions_ms += ms_since(t0);
  }
  if (!peak.high) {
    const int valid = peak.height() - (clusters.empty() ? 0 : clusters.front().invalid_votes);
    if (low_peak_consistent(clusters, valid)) {
      Hypothesis h = make(clusters.front());
      h.positions = representative_positions(clusters.front(), params.possible_interval);
      possible.push_back(std::move(h));
    }
    st.possible_ms += ms_since(t0);
  }
}

}  // namespace

void pair_hypotheses(Frame& f, int m, std::vector<Hypothesis>& detected, std::vector<Hypothesis>& possible,
                     std::vector<HoughCell>& cells) {
  const ObjectModel& model = f.object(m);
  RecognitionStats& st = f.stats;
  auto t0 = SteadyClock::now();
  PairMatchCounts counts;
  const std::vector<Vote> votes = match_pairs(model, m, f.features, f.params, counts);
  HoughSpace hough(f.params.hough_bin);
  for (std::size_t v = 0; v < votes.size(); ++v) hough.add(votes[v].R_CO_folded, static_cast<int>(v));
  st.comparisons += counts.comparisons;
  st.far_pairs += counts.far_pairs;
  st.votes += counts.votes;
  st.hough_bytes += hough.bytes();
  st.hough_dense_bytes += hough.dense_bytes();
  st.voting_ms += ms_since(t0);

  t0 = SteadyClock::now();
  const std::vector<Peak> peaks = find_peaks(hough, votes, model, m, f.params);
  st.peaks_ms += ms_since(t0);
  std::set<std::int64_t> high_cells;
  for (const auto& p : peaks) {
    ++st.peaks;
    if (p.high)
      ++st.high_peaks;
    else
      ++st.low_peaks;
    if (p.high)
      for (int v : p.votes) high_cells.insert(hough.key(hough.cell_of(votes[v].R_CO_folded)));
  }
  for (const auto& [k, ids] : hough.cells())
    cells.push_back({m, hough.cell_center(hough.cell(k)), static_cast<int>(ids.size()), high_cells.count(k) > 0});

  for (const auto& peak : peaks) peak_hypotheses(f, m, peak, votes, detected, possible);
}

}  // namespace binpick::recognition::detail
