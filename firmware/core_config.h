// One mapping from crawl6d.toml's keys to the real-time core's settings, shared by crawl6d
// and the host simulation so both run the core the same way.
#pragma once

#include "firmware/config.h"
#include "firmware/rt_core.h"

namespace crawl6::firmware {

// Slew limit per tick becomes rad/s at the configured loop rate; the rest maps one to one.
// The result still has to pass validate() of its parts (crawl6d checks it at start-up).
CoreConfig core_config(const DaemonConfig& config);

}  // namespace crawl6::firmware
