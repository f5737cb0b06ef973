// C++ emission: the generated set as constexpr tables/gait_table.h data.
#pragma once

#include <string>

#include "tools/tablegen/generate.h"

namespace crawl6::tools::tablegen {

// The C++ source of the set (defines crawl6::tables::builtin_table_set() of tables/builtin_tables.h).
std::string emit_cpp(const GeneratedSet& set);

}  // namespace crawl6::tools::tablegen
