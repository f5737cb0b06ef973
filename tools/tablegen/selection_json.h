// tablegen's JSON files: the gait requests `select` searches for (tables/gaits.json) and the
// selection file it writes and `generate` reads (tables/selection.json).
#pragma once

#include <string>
#include <vector>

#include "tools/tablegen/gait_spec.h"

namespace crawl6::tools::tablegen {

std::string selection_to_json(const Selection& s);
// Throws std::runtime_error naming source and field.
Selection selection_from_json(const std::string& text, const std::string& source);

// The requests of a gait requests file ("format": "crawl6 gait requests", tables/README.md).
// Throws std::runtime_error naming source and field, e.g. "gaits.json: gaits[2].step: ...".
std::vector<GaitRequest> requests_from_json(const std::string& text, const std::string& source);

}  // namespace crawl6::tools::tablegen
