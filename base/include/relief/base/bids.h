// BIDS entity labels (sub-<label>, ses-<label>, task-<label>): the rule that
// keeps observer IDs and task names safe to use in file names.
#ifndef RELIEF_BASE_BIDS_H_
#define RELIEF_BASE_BIDS_H_

#include <string_view>

namespace relief {

/// The longest label Relief accepts.
inline constexpr size_t kMaxBidsLabelLength = 64;

/// True for 1 to kMaxBidsLabelLength ASCII letters and digits, the BIDS
/// label alphabet (no '-', '_', '.', '/', spaces or anything else).
bool IsBidsLabel(std::string_view text);

}  // namespace relief

#endif  // RELIEF_BASE_BIDS_H_
