// Recognition's parameters (DESIGN.md §6): features, pair votes, the Hough space, positions, and the
// depth checks beyond the paper. Scene key `recognition` (scenes/README.md lists every key and default).
#pragma once

namespace binpick {

/// Depth verification of hypotheses against the range image (beyond the paper, DESIGN.md §6.7).
/// Scene key `recognition.verify`.
struct VerifyParams {
  double sample_spacing = 0.004;      ///< m between the model surface samples that verify and rank
  double coarse_spacing = 0.008;      ///< m, the sparser samples that place along lines, search and gate
  double inlier_tolerance = 0.004;    ///< m: a sample this close to the measured depth is confirmed
  double see_through_margin = 0.005;  ///< m: measured farther than the model by more than this contradicts it
  double max_see_through = 0.05;      ///< fraction of the measured samples a detection may contradict
  int min_samples = 20;               ///< measured samples needed before the see-through bound applies
  /// Of the samples facing the camera, the fraction a detection must confirm (0.35 left partly covered
  /// castings on light-section heaps just short; 0.3 keeps precision).
  double min_inlier_fraction = 0.3;
  double min_free_inlier_fraction = 0.5;  ///< of its confirmed pixels, those no stronger detection took
  int min_inliers = 10;                   ///< confirmed samples (and free ones) a detection holds at least
  double through_weight = 3.0;            ///< a contradicted sample outweighs a confirmed one this much
  /// Between rival poses of one object (a face's turns, half-turned twins): weight of a sample hidden
  /// behind the seen surface (neutral for verification, where another object may cover it).
  double hidden_weight = 1.0;
  double max_possible_see_through = 0.5;  ///< possible objects: representatives contradicted beyond this go
  int claim_cell_px = 5;                  ///< px: cells of the claim grid (about the sample spacing in the image)
  double rival_overlap = 0.5;             ///< shared cells (of the smaller pose's) that make two poses rivals
  /// Count only the samples the part itself does not hide from the camera (a part with cavities,
  /// pins or ribs hides much of its own camera-facing surface); per view direction, computed once.
  bool self_occlusion = false;
  int view_directions = 128;  ///< directions over the sphere the self-occlusion is computed for
  /// Of the image cells just outside a detection's outline (beside a face seen within 60° of
  /// head-on), the fraction whose measured point may lie in that face's plane: a pose inside a
  /// larger surface of something else (a cap posed into a box's top) shows that surface carrying
  /// on. 1 = no outline test.
  double max_outline_continuation = 1.0;
  int min_outline_cells = 8;  ///< cells the outline test needs before it judges
};

/// Low Hough peaks tried as detections (beyond the paper: an object showing only a cylinder and
/// parallel faces cannot give more votes), under a stricter verification. Scene key `recognition.low_peaks`.
struct LowPeakParams {
  int min_votes = 3;                  ///< peaks of at least this many votes
  double max_see_through = 0.03;      ///< fraction of the measured samples
  double min_inlier_fraction = 0.35;  ///< of the facing samples ...
  double min_measured_inliers = 0.6;  ///< ... or, where shadows hide many, of the measured ones ...
  double min_facing_inliers = 0.2;    ///< ... with at least this of the facing ones
};

/// Poses from one whole visible face (beyond the paper): its covering rectangle fixes the pose up to
/// a half turn, the image decides. Scene key `recognition.single_face`.
struct FacePoseParams {
  bool enabled = true;
  /// Each rectangle side at least this of the model face's: 0.8-0.85 let a smaller face pass for a
  /// larger one of like shape (the block's ends and long sides differ by 10-20 % a side).
  double min_fill = 0.9;
  double slack = 0.004;                ///< m a scene rectangle side may exceed the model's
  double min_share = 0.3;              ///< of the largest face's area: faces large enough to pose from alone
  double margin = 8.0;                 ///< fine depth score the best turn of a face must lead the others by
  double max_turn = 0.16;              ///< rad: turns about the face normal tried either way
  double turn_step = 0.04;             ///< rad between them (then halved twice around the best)
  double shift = 0.002;                ///< m: shifts in the face's plane tried (then halved once)
  double nudge = 0.001;                ///< m: fine shifts at verification (then halved) ...
  double max_nudge_see_through = 2.0;  ///< ... of a pose within this many times the see-through bound
};

/// Local searches and twin choices. Scene key `recognition.search`.
struct PoseSearchParams {
  double line_step = 0.006;  ///< m between positions tried along a vote's free line
  int max_line_steps = 24;
  double twin_margin = 5.0;            ///< coarse depth score a half-turned twin must gain to replace a pose
  double reference_spacing = 0.0015;   ///< m: dense samples the near-symmetry test compares against
  double symmetry_tolerance = 0.0025;  ///< m: a turned sample this close to the surface is unchanged
  double min_near_symmetry = 0.6;      ///< fraction of the surface a half turn must keep to be a near-symmetry
};

/// Point-pair votes (Drost et al. 2010) for parts that pairs of planes and cylinders cannot pose:
/// pairs of oriented surface points fix the whole pose; each scene reference point's best pose is a
/// dot vote in the orientation Hough space, its position attached. Scene key `recognition.point_pairs`.
struct PointPairParams {
  bool enabled = false;
  double sampling = 0.05;         ///< point spacing, relative to the model's diameter (Drost's 0.05)
  int angle_bins = 15;            ///< over [0, pi] for the pair feature's angles (12 degrees)
  int reference_step = 5;         ///< every k-th scene point is a reference point
  int min_votes = 10;             ///< table entries that must agree on a reference point's pose
  int high_threshold = 5;         ///< reference points agreeing on an orientation: a detected object ...
  int low_threshold = 2;          ///< ... or a possible one
  double cluster_fraction = 0.1;  ///< positions within this fraction of the diameter are one object
  int icp_iterations = 10;        ///< refinement of each pose against the range image (0 = none)
};

struct RecognitionParams {
  // features
  double normal_radius_px = 3;        ///< half window for normal estimation
  double plane_angle_tol = 0.12;      ///< rad, region growing normal tolerance
  double plane_distance_tol = 0.002;  ///< m, region growing distance tolerance
  int min_region_pixels = 60;
  double min_plane_area = 2.0e-4;  ///< m²
  bool cylinders = true;
  // pair matching
  double pair_angle_tol = 0.12;    ///< rad
  double size_tolerance = 1.3;     ///< a patch may be this much larger than its model face
  double max_pair_distance = 0.0;  ///< m, 0 = model diameter
  // Hough space
  double hough_bin = 0.1745;  ///< rad (10°), bin size of each rotation axis
  int high_threshold = 5;     ///< paper: 5
  int low_threshold = 2;
  // positions
  double cluster_radius = 0.01;      ///< m
  double possible_interval = 0.01;   ///< m, spacing of representative positions
  double conflict_tolerance = 0.01;  ///< m
  // beyond the paper
  bool refine = true;
  bool verify = true;
  VerifyParams verification;
  LowPeakParams low_peaks;
  FacePoseParams single_face;
  PoseSearchParams search;
  PointPairParams point_pairs;
};

}  // namespace binpick
