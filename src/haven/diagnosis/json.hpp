#pragma once
// The Diagnosis as a JSON document (docs/formats/diagnosis-json.md): what `haven diagnose
// --json` prints and what the planner can read back as its health input. Ids, not indices,
// so the document stays readable; reading maps them back through the same model.
// Deterministic: the same Diagnosis gives the same bytes (keys in a fixed order, lists sorted).
#include <optional>
#include <string>
#include <string_view>

#include "haven/core/error.hpp"
#include "haven/diagnosis/diagnosis.hpp"
#include "haven/fml/compiled_model.hpp"

namespace haven::diagnosis {

inline constexpr const char* kDiagnosisFormatTag = "haven-diagnosis";
inline constexpr int kDiagnosisFormatVersion = 1;

// The procedure to fly first: the best-scoring procedure over all groups (ties: the group with
// the lower first fault), with the index of its group. nullopt when no group can be split.
struct Recommendation {
  std::size_t group = 0;
  RankedProcedure procedure;
};
std::optional<Recommendation> recommended_procedure(const Diagnosis& diagnosis);

// Pretty-printed with two-space indentation and a final newline.
std::string to_json(const Diagnosis& diagnosis, const fml::CompiledModel& model);

// Reads a document written by to_json for the same model. ErrorKind::parse on malformed JSON,
// a wrong format tag or version, or ids the model does not have.
core::Result<Diagnosis> diagnosis_from_json(std::string_view text, const fml::CompiledModel& model,
                                            const std::string& file_name = "<diagnosis>");

}  // namespace haven::diagnosis
