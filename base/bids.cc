#include "relief/base/bids.h"

#include <algorithm>

namespace relief {

bool IsBidsLabel(std::string_view text) {
  return !text.empty() && text.size() <= kMaxBidsLabelLength &&
         std::all_of(text.begin(), text.end(), [](char c) {
           return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                  (c >= '0' && c <= '9');
         });
}

}  // namespace relief
