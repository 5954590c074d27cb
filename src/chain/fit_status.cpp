#include "substation_perception/chain/fit_status.h"

namespace substation_perception
{
namespace core
{
const char* toString(FitStatus status)
{
  switch (status)
  {
    case FitStatus::kOk:
      return "ok";
    case FitStatus::kInvalidInput:
      return "invalid_input";
    case FitStatus::kSizeMismatch:
      return "size_mismatch";
    case FitStatus::kDuplicateId:
      return "duplicate_id";
    case FitStatus::kIdMissing:
      return "id_missing";
    case FitStatus::kFullMask:
      return "full_mask";
    case FitStatus::kEmptyMask:
      return "empty_mask";
    case FitStatus::kAllInvalid:
      return "all_invalid";
    case FitStatus::kTooFewPoints:
      return "too_few_points";
    case FitStatus::kNoPlane:
      return "no_plane";
    case FitStatus::kDegenerate:
      return "degenerate";
    case FitStatus::kNotUpright:
      return "not_upright";
  }
  return "unknown";
}

}  // namespace core
}  // namespace substation_perception
