#pragma once
// Exporters of a compiled model: the D-matrix of one mode as CSV (docs/formats/dmatrix-csv.md)
// or as a text table, DOT views of the system (components, ports, wires, propagation) and of the
// function tree, and a human summary (counts, modes, matrix shapes, ambiguity groups). All are
// deterministic: the order is the model's order, never a hash order.
#include <cstddef>
#include <string>
#include <vector>

#include "haven/fml/compile.hpp"
#include "haven/fml/compiled_model.hpp"

namespace haven::fml {

// Header `test,active,<fault ids…>`, then one row per test observable in `mode`.
std::string dmatrix_csv(const CompiledModel& model, std::size_t mode);

// The same matrix for people: a legend of fault columns, then one line per observable test.
std::string dmatrix_text(const CompiledModel& model, std::size_t mode);

std::string dot_system(const Compilation& compilation);
std::string dot_functions(const CompiledModel& model);

// Faults grouped by their D-matrix row in `mode` over the observable tests that pass `use`
// (e.g. passive tests only). Faults no such test sees are left out; groups (of size ≥ 1) are in
// order of their first fault.
std::vector<std::vector<std::size_t>> ambiguity_groups(const CompiledModel& model, std::size_t mode,
                                                       bool include_active);

// Counts, modes, D-matrix shape per mode, passive ambiguity groups and whether the active tests
// split them.
std::string model_summary(const Compilation& compilation);

}  // namespace haven::fml
