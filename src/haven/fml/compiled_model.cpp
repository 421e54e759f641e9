#include "haven/fml/compiled_model.hpp"

#include <algorithm>

namespace haven::fml {

namespace {
template <typename Items, typename Key>
std::size_t find_index(const Items& items, const std::string& id, Key key) {
  for (std::size_t i = 0; i < items.size(); ++i)
    if (key(items[i]) == id) return i;
  return kNone;
}
}  // namespace

std::size_t CompiledModel::mode_index(const std::string& mode) const {
  return find_index(modes, mode, [](const std::string& m) -> const std::string& { return m; });
}
std::size_t CompiledModel::fault_index(const std::string& id) const {
  return find_index(faults, id, [](const FaultInfo& f) -> const std::string& { return f.id; });
}
std::size_t CompiledModel::test_index(const std::string& id) const {
  return find_index(tests, id, [](const TestInfo& t) -> const std::string& { return t.id; });
}
std::size_t CompiledModel::function_index(const std::string& id) const {
  return find_index(functions, id,
                    [](const FunctionInfo& f) -> const std::string& { return f.id; });
}

}  // namespace haven::fml
