#pragma once
// One conveying evaluation: a design, a material, a shape, a screw speed and a seed in, the
// specific throughput m_rev with its 95 % confidence interval (or the reason there is none)
// out. The stages run one way and each is cached by the hash of its inputs:
//   design -> simulated section (fidelity cuts) -> meshes (geometry/<hash>/)
//          -> LIGGGHTS case (templates/conveying.in) -> run (runs/<hash>/, stopped early
//             once the interval is tight) -> throughput series -> steady state -> metrics.
// docs/conveying.md describes the set-up and every fidelity choice.
//
// This is the module's entry point for other modules; its parts, in the order data flows:
//   Settings.hpp       what a fidelity means, and the settings a run may change
//   Request.hpp        one evaluation's inputs, and where evaluations run
//   Section.hpp        the simulated section, its meshes and its flux zone
//   ConveyingCase.hpp  the LIGGGHTS case
//   Analysis.hpp       the steady state and m_rev of a run's series; the stop rule
//   Records.hpp        (private) the run folder's csv, svg, provenance and metrics
//   Diagnostics.hpp    the bed at the end of the steady window
// and this file runs them: locate, simulate.

#include <filesystem>

#include "designer/conveying/Analysis.hpp"
#include "designer/conveying/ConveyingCase.hpp"
#include "designer/conveying/Request.hpp"
#include "designer/conveying/Section.hpp"
#include "designer/conveying/Settings.hpp"

namespace designer::conveying {

/// Where an evaluation's results live: its section's meshes (built here if missing) and its
/// run folder, named by the hash of the case. A sweep plans with this and later finds the
/// result that `designer simulate` (local or on a cluster node) wrote there.
struct Location {
  std::filesystem::path geometry;    ///< <out>/geometry/<section hash>/
  std::filesystem::path run_folder;  ///< <out>/runs/<case hash>/
};
[[nodiscard]] Location locate(const Request& request, const Context& context);

/// Runs (or re-uses) one evaluation and writes into its run folder: throughput.csv,
/// throughput.svg, metrics.json, provenance.json (each written atomically). Throws
/// core::Interrupted on Ctrl-C and core::DesignError when the geometry cannot be built.
[[nodiscard]] Result simulate(const Request& request, const Context& context);

}  // namespace designer::conveying
