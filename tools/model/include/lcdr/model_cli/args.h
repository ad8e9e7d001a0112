// lcdr-model's numeric arguments follow the project-wide rules of lcdr/cli/args.h
// ("X,Y,Z" lists, finite numbers only, messages naming the option).
#pragma once

#include "lcdr/cli/args.h"

namespace lcdr::model_cli {

using cli::ArgumentError;
using cli::parseNumber;
using cli::parseNumberList;
using cli::parseVector3;

}  // namespace lcdr::model_cli
