// A coarser stand-in for a fine mesh doing the same motion, so that a per-triangle statistic (the
// strain histograms) sees a body at one resolution relative to its size whatever resolution it
// was modelled or scanned at. Strain differentiates positions: the same vertex noise, relative to
// the body, turns into larger strains on smaller triangles, and a noise estimate made of them
// widens the normalisation until the motion's own strains fall into the lowest bins. Averaging
// each patch of fine vertices into one removes most of that noise (independent noise shrinks as
// the square root of the vertices averaged) and gives triangles of the coarse size back.
#ifndef GALLOP_CORE_ANALYSIS_MESH_COARSENING_H_
#define GALLOP_CORE_ANALYSIS_MESH_COARSENING_H_

#include <optional>

#include "core/types.h"

namespace gallop {

// Clusters of radius r leave coarse edges of about 1.45 r on average (measured on the tuning
// part's quadrupeds subdivided to an eighth of the cell edge or finer), so this radius per cell
// edge gives a coarse mesh whose mean edge is about the cell edge.
inline constexpr double kClusterRadiusPerCellEdge = 0.69;

// Coarse triangles whose frame-0 area is below this fraction of the mean coarse triangle's are
// dropped: vertex clustering leaves slivers whose strains are dominated by rounding.
inline constexpr double kCoarseSliverAreaRatio = 0.05;

// The mesh coarsened to a mean edge of about `cell_edge` (> 0) times the body's size, or nullopt
// when it is not at least twice as fine as that (frame 0's mean edge >= cell_edge / 2 x size),
// when `cell_edge` is not > 0, or when no coarse triangle would remain. The size is the diagonal
// of frame 0's box in the vertices' principal axes (the axis-aligned box's diagonal, as
// RelativeMeanEdge takes it, for a body aligned with the axes).
//
// Vertices are clustered over the mesh's edges, never across a gap: in ascending vertex order,
// each vertex not yet in a cluster starts one and gathers, breadth first along edges, every
// unclustered vertex within kClusterRadiusPerCellEdge x cell_edge x size of it in frame 0. A
// cluster's position in every frame is the mean of its vertices'. Each fine triangle whose three
// vertices fall in three clusters gives the coarse triangle of those clusters, once (the first such
// fine triangle's orientation), less slivers (kCoarseSliverAreaRatio). Deterministic; invariant to
// rigid motion and uniform scale of the animation up to rounding (a vertex on a cluster's rim may
// change sides). Vertices of no triangle join no cluster. Cost O(M V) time, one M x clusters x 3
// float array.
std::optional<DeformingMesh> CoarsenedMesh(const DeformingMesh& mesh, double cell_edge);

}  // namespace gallop

#endif  // GALLOP_CORE_ANALYSIS_MESH_COARSENING_H_
