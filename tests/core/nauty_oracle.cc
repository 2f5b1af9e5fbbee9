#include "tests/core/nauty_oracle.h"

#include <cstddef>
#include <string>
#include <vector>

// Last, so that its macros cannot rewrite the headers above.
#include <nauty.h>

namespace gallop::testing {

std::string NautyCanonicalForm(const Graph& g, bool with_kinds) {
  const int n = g.num_nodes();
  std::string form = std::to_string(n) + ":";
  if (n == 0) return form + ":";
  const int m = SETWORDSNEEDED(n);
  // Aborts when the header and the library disagree on the word size or on n.
  nauty_check(WORDSIZE, m, n, NAUTYVERSIONID);
  std::vector<graph> adjacency(static_cast<size_t>(m) * n, 0);
  std::vector<graph> canonical(static_cast<size_t>(m) * n, 0);
  for (const auto& [u, v] : g.edges) ADDONEEDGE(adjacency.data(), u, v, m);

  // The colour partition: lab lists the vertices cell by cell (rigid, then deformed), ptn[i] is
  // 0 where a cell ends. Without kinds, one cell holds every vertex.
  std::vector<int> lab, ptn, orbits(n);
  lab.reserve(n);
  for (const NodeKind kind : {NodeKind::kRigid, NodeKind::kDeformed}) {
    const size_t cell_start = lab.size();
    for (int v = 0; v < n; ++v) {
      if (!with_kinds || g.kinds[v] == kind) lab.push_back(v);
    }
    for (size_t i = cell_start; i < lab.size(); ++i) ptn.push_back(i + 1 < lab.size() ? 1 : 0);
    if (!with_kinds) break;
  }

  DEFAULTOPTIONS_GRAPH(options);
  options.getcanon = TRUE;
  options.defaultptn = FALSE;
  statsblk stats;
  densenauty(adjacency.data(), lab.data(), ptn.data(), orbits.data(), &options, &stats, m, n,
             canonical.data());

  // lab[p] is now the vertex at canonical position p; the canonical graph alone does not say
  // which positions hold which colour, so the kinds in canonical order join it.
  if (with_kinds) {
    for (int p = 0; p < n; ++p) form += g.kinds[lab[p]] == NodeKind::kRigid ? 'r' : 'd';
  }
  form += ':';
  static constexpr char kHex[] = "0123456789abcdef";
  for (const graph word : canonical) {
    for (int shift = WORDSIZE - 4; shift >= 0; shift -= 4) form += kHex[(word >> shift) & 15];
  }
  return form;
}

}  // namespace gallop::testing
