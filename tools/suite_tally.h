#pragma once
// The score of a concealed-effect suite: the confusion of what was expected
// against what the diagnosis named, the right names among the concealed
// cases and the alarms among the null ones, printed as Markdown.

#include <cstdio>
#include <map>
#include <string>

namespace ejectid::tools {

class SuiteTally {
 public:
  // `expected` is "none" (or empty) for a null case.
  void Add(const std::string& expected, const std::string& named, bool null_case) {
    ++confusion_[expected][named];
    if (null_case) {
      ++nulls_;
      if (named != "none") ++false_alarms_;
    } else {
      ++concealed_;
      if (named == expected) ++right_;
    }
  }

  void Print() const {
    std::printf("\nConfusion (rows: expected, columns: named)\n\n");
    for (const auto& [expected, row] : confusion_) {
      std::printf("- %s:", expected.c_str());
      for (const auto& [named, count] : row) std::printf(" %s x%d", named.c_str(), count);
      std::printf("\n");
    }
    std::printf(
        "\nright effect named: %d of %d concealed cases (%.0f %%); false alarms: %d of %d null cases\n",
        right_, concealed_, concealed_ ? 100.0 * right_ / concealed_ : 0.0, false_alarms_, nulls_);
  }

 private:
  std::map<std::string, std::map<std::string, int>> confusion_;
  int right_ = 0, concealed_ = 0, false_alarms_ = 0, nulls_ = 0;
};

}  // namespace ejectid::tools
