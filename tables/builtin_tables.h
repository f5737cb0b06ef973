// The gait table set compiled into crawl6d: one function, defined by whichever table library
// the build links (the generated tables once tools/ produces them, else a stand-only set).
#pragma once

#include "tables/gait_table.h"

namespace crawl6::tables {

// Static storage, valid for the whole program.
const TableSet& builtin_table_set();

}  // namespace crawl6::tables
