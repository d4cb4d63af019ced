// Parallel-jaw grasps synthesized from an object's mesh: antipodal contact pairs that fit the jaws
// and that the fingers and palm can reach without passing through the part, ranked by quality.
#pragma once

#include "binpick/core/gripper.hpp"
#include "binpick/core/object_model.hpp"

#include <string>
#include <vector>

namespace binpick {

/// What synthesize_grasps() searches and keeps. Lengths in metres, angles in radians.
struct GraspSynthesisParams {
  /// Coulomb friction between finger pads and part: a contact holds when its normal lies within
  /// atan(friction) of the jaw axis.
  double friction = 0.5;
  double clearance = 0.01;            ///< the jaws open to the contact distance plus this
  double min_width = 0.002;           ///< narrower contact pairs are edges or slivers, not grasps
  double sample_spacing = 0.0;        ///< surface samples this far apart; 0 = diameter / 30 within [2, 5] mm
  int approach_samples = 24;          ///< approach directions tested about each jaw axis (every 15°)
  double contact_tolerance = 5e-4;    ///< a pad touches the part where its surface lies this close to the pad plane
  double suppression_distance = 0.0;  ///< grasps with centres closer than this (0 = the finger width) ...
  double suppression_angle = 0.26;    ///< ... and axes within this angle are one grasp: the better is kept
  int max_grasps = 24;                ///< the best this many are kept
};

/// Counts of what the search saw, for the report and for the warning when nothing is left.
struct GraspSynthesisStats {
  int surface_samples = 0;  ///< points sampled on the surface, each probed along its inward normal
  int feature_centres = 0;  ///< probes through face centroids and along cylinder axes
  int antipodal = 0;        ///< contact pairs with both normals within the friction cone
  int within_opening = 0;   ///< of those, narrow enough for the jaws (contact distance + clearance)
  int evaluated = 0;        ///< of those, tested for approach clearance (the others were suppressed first)
  int clear = 0;            ///< of those, with an approach on which fingers and palm clear the part
  double narrowest = 0.0;   ///< m, the smallest antipodal contact distance (0 when there is none)
  double seconds = 0.0;     ///< wall-clock time of the search (not deterministic; for the report)
};

struct GraspSynthesis {
  std::vector<GraspPoint> grasps;  ///< best first, every one with its quality
  GraspSynthesisStats stats;
  std::string warning;  ///< one line naming the model and why no grasp was found; empty when grasps were found
};

/// Searches parallel-jaw grasps on `model.mesh` (object frame, metres) for `gripper`:
///
/// Candidates are lines into the part: through every face centroid along the face's inward
/// normal, along every cylinder axis, and through surface samples (one per `sample_spacing` cell
/// and normal direction) along their inward normals. Where a line enters and later leaves the
/// part, the two points are a contact pair; its axis is turned to the bisector of the two
/// opposed normals (and the contacts found again on that axis) so both normals share the
/// friction cone. A pair is kept when both normals lie within atan(friction) of the axis, its
/// width is at least min_width and width + clearance fits max_opening.
///
/// Clearance against the part itself, for each of `approach_samples` directions about the jaw
/// axis: the open fingers and the palm swept along the approach from one diameter away down to
/// the grasp, and each finger's closing sweep from the open position to contact_tolerance
/// before its contact, must not intersect the mesh (the fingers reach finger_reach past the
/// grasp centre). The largest run of clear directions becomes approach_O (its middle) and
/// approach_range (half its width); when every direction is clear the approach stays free.
///
/// Quality (GraspQuality), the mean of three terms in [0, 1]:
///  - centre of mass: 1 - com_offset / (diameter / 2), at least 0 (a grasp through the centre of
///    mass needs no friction torque to hold the part level);
///  - contact: on each side, the share of a disc of radius finger_half_extents.x around the
///    contact (the pad's half width) where the part's surface lies within contact_tolerance of
///    the pad plane; the smaller side counts (flat patches resist twisting and pose errors);
///  - friction-cone margin: cone_margin / atan(friction).
///
/// Reduction: a grasp within suppression_distance and suppression_angle of a better one, or of
/// the image of a better one under a symmetry of the model (model.symmetries about
/// symmetry_center_O, and rotations about continuous_symmetry_axis_O), is dropped, so each
/// symmetry orbit keeps one representative. Grasps through face centroids and along cylinder
/// axes (the grasps a designer marks, like the paper's "two ends of the large cylinder") are
/// dropped only as near-duplicates of each other (2 mm, 5°), never for a surface sample.
/// Deterministic: no random numbers; the same model and parameters give the same grasps.
/// Throws InputError for parameters out of range (naming the parameter).
GraspSynthesis synthesize_grasps(const ObjectModel& model, const GripperModel& gripper, const GraspSynthesisParams& params = {});

/// The table `binpick model` prints: the count and the best `rows` grasps with their scores.
std::string describe_grasps(const std::vector<GraspPoint>& grasps, int rows = 5);

/// One line on the search: counts at each stage and the time taken.
std::string describe_grasp_search(const GraspSynthesis& result, const GripperModel& gripper, const GraspSynthesisParams& params);

}  // namespace binpick
