// The process log lives in core (core/log.h), where hal reaches it too; app code names it
// as am::app::log.
#pragma once

#include "core/log.h"

namespace am::app {

using am::log;
using am::LogLevel;
using am::parseLogLevel;
using am::setLogLevel;

}  // namespace am::app
