// A header that breaks the dependency rule: the layout check must reject it (test layout_rule_catches_violation).
#pragma once
#include "substation_perception/sim/renderer.h"
