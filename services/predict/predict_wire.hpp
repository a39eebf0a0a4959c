// The predict core's request on the wire and back: one place for the field-by-field mapping that the
// service, meridianctl and the scenario runner share.
#pragma once
#include "predictPubSubTypes.h"
#include "predict_core.hpp"

namespace meridian::predict {

/// A TargetRequest as the core's Request (parser errors then name "request").
Request from_wire(const meridian::msg::TargetRequest& r);
/// The core's Request as a TargetRequest; antenna, stamp and sequence are the caller's.
meridian::msg::TargetRequest to_wire(const Request& r);

}  // namespace meridian::predict
