// The demo's table: per object of Exp. 2, true and estimated K_s, k_p (Eq. 14), and the feedback
// stiffness K_m the scripted operator felt at the grip with the variable mapping and with the
// constant one (each object runs once in each condition), the neighbour changes computed from those
// measurements, and the formula k_f*k_p*K_s beside them, labelled as such.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "rt/config/config.hpp"

namespace teleop::demo {

struct TrialRow {
    int trial = 0;
    bool done = false;
    std::string precontact, abort, condition = "variable";
    double ks_si = 0, ks_paper = 0, confidence = 0, kp_deg = 0, km_felt = 0, km_product = 0, f_at_d = 0;
    int squeezes = 0, fitted = 0, attempts = 0;
    double max_force = 0, max_fm = 0;
};

// Reads teleopd's --results CSV; false with *error when it is missing or malformed.
bool read_trials(const std::string& path, std::vector<TrialRow>* rows, std::string* error);

// Prints the table for the slave's object list: the variable trials (in list order) paired with the
// constant trials on the same objects. Returns the number of trials that failed a check (variable:
// pre-contact without k_p, K_s off by more than max_error; both: fewer than three squeezes, no
// fitted squeeze).
int print_table(std::FILE* out, const config::TeleopConfig& slave, const config::TeleopConfig& master,
                const std::vector<TrialRow>& rows, double max_error);

}  // namespace teleop::demo
