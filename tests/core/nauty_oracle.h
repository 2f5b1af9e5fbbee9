// nauty (McKay & Piperno 2014) as an independent canonical labelling of vertex-coloured graphs,
// the oracle of tests/core/graph_canonical_nauty_test.cc. Kept behind this header so that
// nauty.h, whose macros (TRUE, MIN, ADDELEMENT...) and global `graph` typedef would collide
// with gtest, absl and Eigen, is included by nauty_oracle.cc alone.
#ifndef GALLOP_TESTS_CORE_NAUTY_ORACLE_H_
#define GALLOP_TESTS_CORE_NAUTY_ORACLE_H_

#include <string>

#include "core/graph.h"

namespace gallop::testing {

// nauty's canonical form of `g`: equal for two graphs iff they are isomorphic, with node kinds
// as vertex colours when `with_kinds` (only kind-preserving isomorphisms count). Node sizes are
// ignored. Exact for any size (no search budget); the string format is unrelated to
// CanonicalForm()'s, so only equality of two nauty forms means anything. Call from one thread
// at a time (nauty keeps its work space in globals unless built with thread-local storage).
std::string NautyCanonicalForm(const Graph& g, bool with_kinds);

}  // namespace gallop::testing

#endif  // GALLOP_TESTS_CORE_NAUTY_ORACLE_H_
