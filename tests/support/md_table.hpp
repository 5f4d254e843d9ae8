// Reading the docs' markdown tables, for the suites that check a doc table against the code's
// one declaration (test_config_docs: config keys; test_telemetry_docs: telemetry fields).
#pragma once

#include <string>
#include <vector>

namespace teleop::test {

inline std::string trim(const std::string& s) {
    const auto a = s.find_first_not_of(' '), b = s.find_last_not_of(' ');
    return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

// The cells of a table row "| a | b \| c | d |" (an escaped \| stays inside its cell).
inline std::vector<std::string> cells(const std::string& row) {
    std::vector<std::string> out;
    std::string cur;
    for (std::size_t i = 1; i < row.size(); ++i) {
        if (row[i] == '|' && row[i - 1] != '\\') {
            out.push_back(trim(cur));
            cur.clear();
        } else {
            cur += row[i];
        }
    }
    return out;
}

}  // namespace teleop::test
