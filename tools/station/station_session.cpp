// The station's experiment session: the procedure that drives the rig presentation by
// presentation, the answers (page or grip buttons) recorded before the procedure moves on, and
// the /api/session routes.
#include "tools/station/station.hpp"

#include "tools/station/request.hpp"

namespace teleop::station {

using nlohmann::json;

namespace {

// A session's parameters as the procedure takes them (Session::start checks the rest).
bool procedure_spec(const json& j, experiment::ProcedureSpec* spec, std::string* why) {
    if (!j.is_object()) return *why = "a session is a JSON object {participant, experiment, seed}", false;
    const auto e = j.find("experiment"), seed = j.find("seed");
    if (e == j.end() || !e->is_string()) return *why = "experiment: \"exp1\" or \"exp2\"", false;
    if (seed == j.end() || !seed->is_number_unsigned()) return *why = "seed: a non-negative integer", false;
    spec->experiment = e->get<std::string>();
    spec->seed = seed->get<std::uint64_t>();
    const json order = j.value("mapping_order", json::array({"variable", "constant"}));
    if (!order.is_array()) return *why = "mapping_order: an array of \"constant\" / \"variable\"", false;
    for (const json& m : order) {
        if (!m.is_string()) return *why = "mapping_order: an array of \"constant\" / \"variable\"", false;
        spec->mapping_order.push_back(m.get<std::string>());
    }
    if (const auto o = j.find("object"); o != j.end()) {
        if (!o->is_string() || o->get<std::string>().empty()) return *why = "object: the staircase's object, a name", false;
        spec->object = o->get<std::string>();
    }
    return true;
}

std::optional<experiment::Procedure> make_procedure(const json& j, const experiment::ProcedureConfig& cfg, std::string* why) {
    experiment::ProcedureSpec spec;
    if (!procedure_spec(j, &spec, why)) return std::nullopt;
    return experiment::Procedure::make(spec, cfg, why);
}

}  // namespace

json Station::procedure_json() const {
    if (!procedure_) return json();
    const experiment::Procedure& pr = *procedure_;
    json j = {{"experiment", pr.experiment()}, {"seed", pr.seed()}, {"mapping_order", pr.mapping_order()}, {"done", pr.done()},
              {"step", pr.step()}, {"objects", pr.config().objects}, {"rig", rig_}};
    if (pr.experiment() == "exp1")
        j["staircase"] = {{"delta_kp_deg_per_m", pr.staircase().delta()}, {"trials", pr.staircase().trials()},
                          {"reversals", pr.staircase().reversal_levels().size()}};
    else
        j["training_round"] = pr.training_round();
    if (pr.done()) return j;
    const experiment::Presentation& s = pr.current();
    j["presentation"] = {{"phase", s.phase}, {"block", s.block}, {"mapping", s.mapping}, {"object", s.object},
                         {"kp_deg_per_m", s.kp_deg_per_m}, {"grasps", s.grasps}, {"interval", s.interval},
                         {"labelled", s.labelled}, {"choices", s.choices}};
    return j;
}

// The rig set for the current presentation: the object placed (the emulated world; on the rig the
// slave refuses and the experimenter's page says what to place), the mapping and k_p when they
// change, a pre-contact under the variable mapping (its K_s sets k_p, Eq. (14)).
void Station::present() {
    rig_ = json::array();
    ++present_gen_;
    if (!procedure_ || procedure_->done()) return;
    const experiment::Presentation& p = procedure_->current();
    if (p.interval == 1 || (p.interval == 0 && !p.choices.empty())) trial_start_ns_ = unix_ns();  // a trial's first presentation
    std::vector<json> cmds = {{{"command", "object"}, {"value", p.object}}};
    const bool remap = p.mapping != commanded_mapping_;
    if (remap) cmds.push_back({{"command", "mapping"}, {"value", p.mapping}});
    if (p.mapping == "constant" && (remap || p.kp_deg_per_m != commanded_kp_)) cmds.push_back({{"command", "kp"}, {"value", p.kp_deg_per_m}});
    if (p.mapping == "variable") cmds.push_back({{"command", "precontact"}});
    commanded_mapping_ = p.mapping;
    commanded_kp_ = p.mapping == "constant" ? p.kp_deg_per_m : 0.0;
    const std::uint64_t gen = present_gen_;
    for (std::size_t i = 0; i < cmds.size(); ++i) {
        rig_.push_back({{"command", cmds[i]}, {"status", "sent"}});
        command(cmds[i], [this, gen, i](int status, json a) {
            if (gen != present_gen_ || i >= rig_.size()) return;  // a later presentation's list
            rig_[i]["status"] = status;
            rig_[i]["text"] = a.value("text", "");
            rig_[i]["reason"] = a.contains("error") ? a["error"] : a.value("reason", json(""));
        });
    }
}

bool Station::open_session(const json& j, std::string* why) {
    const bool manual = j.is_object() && j.contains("manual") && j["manual"] == true;
    if (!manual && !make_procedure(j, options_.procedure, why)) return false;  // checked before a directory exists
    session_ = Session::start(options_.sessions_dir, j, options_.context, why);
    if (!session_) return false;
    procedure_.reset();
    commanded_mapping_.clear();
    commanded_kp_ = 0.0;
    const json side = session_->summary();  // a resumed session goes on as it was started
    if (side.contains("manual") && side["manual"] == true) return true;
    procedure_ = make_procedure(side, options_.procedure, why);
    if (!procedure_ || !procedure_->replay(session_->recovered(), why)) {
        session_.reset();
        procedure_.reset();
        return false;
    }
    if (!session_->recovered().empty()) session_->log_event({{"event", "replayed"}, {"trials", session_->recovered().size()}});
    present();
    return true;
}

void Station::button_answer(std::uint32_t pressed) {
    const std::uint32_t first = 1u << (options_.first_button - 1), second = 1u << (options_.second_button - 1);
    const bool asked = options_.answers_from_buttons && procedure_ && !procedure_->done() && procedure_->experiment() == "exp1" &&
                       !procedure_->current().choices.empty();
    // both at once (or another button) is no answer: the participant presses again
    if (!asked || ((pressed & first) != 0) == ((pressed & second) != 0)) {
        if (options_.answers_from_buttons) ++stats.button_presses_ignored;
        return;
    }
    const std::string choice = (pressed & first) != 0 ? "first" : "second";
    Reply logged = [this, choice](Answer a) {
        if (a.status == 200) ++stats.button_answers;
        if (session_) session_->log_event({{"event", "button_answer"}, {"answer", choice}, {"status", a.status}, {"reply", json::parse(a.body, nullptr, false)}});
    };
    procedure_route("/api/session/answer", {{"answer", choice}}, logged, true);
}

void Station::procedure_route(const std::string& path, const json& j, Reply& reply, bool from_buttons) {
    if (!procedure_) return reply(error_answer(409, "this session is manual: record trials with POST /api/session/trial"));
    std::string why;
    if (path == "/api/session/next") {
        if (!procedure_->next(&why)) return reply(error_answer(409, why));
        session_->log_event({{"event", "next"}, {"step", procedure_->step()}});
        present();
        return reply(json_answer(200, {{"procedure", procedure_json()}}));
    }
    if (!j.is_object() || !j.contains("answer") || !j["answer"].is_string())
        return reply(error_answer(400, "an answer is {\"answer\": NAME}: one of the presentation's choices"));
    if (procedure_->done() || procedure_->current().choices.empty())
        return reply(error_answer(409, procedure_->done() ? "the procedure is over: end the session"
                                                          : "this presentation asks for no answer: next once it was felt"));
    if (options_.answers_from_buttons && !from_buttons && procedure_->experiment() == "exp1")
        return reply(error_answer(409, "this station takes Exp. 1's answers from the Falcon's grip buttons (--answers buttons): "
                                       "button " + std::to_string(options_.first_button) + " = first, button " +
                                       std::to_string(options_.second_button) + " = second"));
    // The answer on a copy: the procedure goes on only once the trial is on disk.
    experiment::Procedure after = *procedure_;
    experiment::TrialRecord r;
    if (!after.answer(j["answer"].get<std::string>(), &r, &why)) return reply(error_answer(400, why));
    r.t_start_unix_ns = trial_start_ns_;
    if (master_.live() && master_.main()) {
        const Values& m = *master_.main();
        const double* conf = m.get("ks_confidence");
        const double* ks = m.get("ks_paper");
        if (r.mapping == "variable" && conf && *conf > 0 && ks) r.ks_paper = *ks;
        const double* kp = m.get("k_p_deg_per_m");
        if (r.experiment == "exp2" && kp) r.kp_comparison_deg_per_m = *kp;  // what the box ran
    }
    json written;
    if (!session_->add_record(r, &written, &why)) return reply(error_answer(500, "the answer was NOT recorded: " + why));
    *procedure_ = std::move(after);
    present();
    reply(json_answer(200, {{"trial", written}, {"procedure", procedure_json()}}));
}

void Station::session_route(const std::string& path, const std::string& body, Reply& reply) {
    const json j = json::parse(body, nullptr, false);
    if (j.is_discarded()) return reply(error_answer(400, "malformed JSON in the request body"));
    std::string why;
    if (path == "/api/session/start") {
        if (session_) return reply(error_answer(409, "a session is open (" + session_->dir() + "): end it first"));
        if (!open_session(j, &why)) return reply(error_answer(400, why));
        json s = session_->summary();
        s["procedure"] = procedure_json();
        return reply(json_answer(200, s));
    }
    if (!session_) return reply(error_answer(409, "no session is open: start one first"));
    if (path == "/api/session/next" || path == "/api/session/answer") return procedure_route(path, j, reply);
    if (path == "/api/session/trial") {
        if (procedure_)
            return reply(error_answer(409, "this session's trials come from its procedure: POST /api/session/answer "
                                           "(a session started with \"manual\": true records by hand)"));
        json written;
        if (!session_->add_trial(j, &written, &why)) return reply(error_answer(400, why));
        return reply(json_answer(200, written));
    }
    if (!session_->end(&why)) return reply(error_answer(500, why));
    json s = session_->summary();
    session_.reset();
    procedure_.reset();
    present();
    reply(json_answer(200, s));
}

}  // namespace teleop::station
