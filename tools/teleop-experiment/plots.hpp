// The experiment's PNG figures, drawn by gnuplot (gnuplot-nox, `make deps`) from .dat tables
// written beside them: Fig. 8 (detections per Δk_p with the fitted function), Fig. 10 (correct
// trials per participant), Fig. 11 (rate per object), felt K_m per object and mapping, the sweeps.
#pragma once

#include <map>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "tools/experiment/protocols.hpp"
#include "tools/experiment/psychometric.hpp"

namespace teleop::experiment_tool {

class Plots {
public:
    explicit Plots(std::string dir) : dir_(std::move(dir)) {}
    void fig8(const std::map<int, std::pair<int, int>>& per_delta, const experiment::PsychometricFit& fit, const std::string& tag);
    void fig10(const std::map<int, int>& variable, const std::map<int, int>& constant);
    void fig11(const std::map<std::string, std::pair<double, double>>& rates, const experiment::ObjectSet& order, const std::string& tag);
    void felt(const std::map<std::string, std::map<std::string, std::pair<double, double>>>& by_mapping,
              const experiment::ObjectSet& order);
    void sweep(const std::vector<std::tuple<std::string, double, double, double>>& bars);
    // Section 5's link delay: per mapping, one-way delay [ms] -> (mean rate, worst object's rate).
    void delay(const std::map<std::string, std::map<double, std::pair<double, double>>>& by_mapping);
    bool ok() const noexcept { return error_.empty(); }
    const std::string& error() const noexcept { return error_; }
    std::string written() const;

private:
    void draw(const std::string& name, const std::string& script);
    std::string dir_, error_;
    std::vector<std::string> written_;
};

}  // namespace teleop::experiment_tool
