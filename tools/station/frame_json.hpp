// What the page's frame says of each box: its newest telemetry sample as JSON, by field name
// (a box of another build may lack a field, or send anything in one: null then, never a throw).
#pragma once

#include <nlohmann/json.hpp>

#include "tools/station/box_view.hpp"

namespace teleop::station {

nlohmann::json master_json(const BoxView& b);
nlohmann::json slave_json(const BoxView& b);
// The link as the master sees it (the slave when the master's segment is not here).
nlohmann::json link_json(const BoxView& master, const BoxView& slave);

}  // namespace teleop::station
