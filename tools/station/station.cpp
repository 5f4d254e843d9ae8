#include "tools/station/station.hpp"

#include <ctime>

#include "control/precontact.hpp"
#include "tools/station/request.hpp"

namespace teleop::station {

using nlohmann::json;

double monotonic_s() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

json Stats::to_json() const {
    return {{"frames", frames}, {"http_requests", http_requests}, {"http_errors", http_errors}, {"ws_accepted", ws_accepted},
            {"ws_closed", ws_closed}, {"ws_bad_messages", ws_bad_messages}, {"ws_protocol_errors", ws_protocol_errors},
            {"frames_dropped", frames_dropped}, {"replies_dropped", replies_dropped}, {"refused_clients", refused_clients}, {"foreign_requests", foreign_requests},
            {"button_answers", button_answers}, {"button_presses_ignored", button_presses_ignored}};
}

namespace {

// The paper's screen (§3.1): the bar's scale and its two marks.
constexpr double kFullScaleN = 10.0, kPreContactMaxN = 2.0, kGraspMaxN = 7.0;

Answer json_answer(unsigned status, const json& j) { return {status, "application/json", json_text(j)}; }
Answer error_answer(unsigned status, const std::string& message) { return json_answer(status, {{"error", message}}); }

json num(const Values& v, const char* name) {
    const double* x = v.get(name);
    return x ? json(*x) : json();
}
// Bits and enumerations only from values that are such (as_u32: a box of another build may send
// anything in a field); otherwise null, as for a field it does not have.
json bits(const Values& v, const char* name) {
    const double* x = v.get(name);
    const std::optional<std::uint32_t> b = x ? as_u32(*x) : std::nullopt;
    if (!b) return json();
    return json::array({(*b & 1u) != 0, (*b & 2u) != 0, (*b & 4u) != 0});
}
template <class E>
json enum_name(const Values& v, const char* name, E last) {
    const double* x = v.get(name);
    const std::optional<std::uint32_t> e = x ? as_u32(*x) : std::nullopt;
    if (!e || *e > static_cast<std::uint32_t>(last)) return json();
    return control::to_string(static_cast<E>(*e));
}

json master_json(const BoxView& b) {
    json j = {{"segment", b.segment()}, {"live", b.live()}, {"status", b.status()}};
    if (!b.live() || !b.main()) return j;
    const Values& m = *b.main();
    j["t_ns"] = num(m, "t_ns");
    j["f"] = {num(m, "f1"), num(m, "f2"), num(m, "f3")};
    j["f_m"] = num(m, "f_m");
    j["contact"] = bits(m, "contact");
    j["selected"] = bits(m, "selected");
    j["link_up"] = num(m, "link_up") == json(1.0);
    j["homed"] = num(m, "homed") == json(1.0);
    j["precontact"] = enum_name(m, "precontact", control::PreContactState::aborted);
    j["abort"] = enum_name(m, "abort", control::PreContactAbort::cancelled);
    j["k_p_deg_per_m"] = num(m, "k_p_deg_per_m");
    const json conf = num(m, "ks_confidence");
    j["ks_confidence"] = conf;
    j["ks_paper"] = conf.is_number() && conf.get<double>() > 0 ? num(m, "ks_paper") : json();  // once known
    j["targets"] = {num(m, "target1"), num(m, "target2"), num(m, "target3"), num(m, "target_spread")};
    // the slave's measured angles from the link report: the hand drawn when the slave's telemetry is elsewhere
    j["slave_q"] = {num(m, "slave_q1"), num(m, "slave_q2"), num(m, "slave_q3"), num(m, "slave_q_spread")};
    j["buttons"] = num(m, "buttons");
    const json vm = num(m, "variable_mapping");
    j["mapping"] = vm.is_number() ? json(vm.get<double>() != 0 ? "variable" : "constant") : json();
    return j;
}

json slave_json(const BoxView& b) {
    json j = {{"segment", b.segment()}, {"live", b.live()}, {"status", b.status()}};
    if (!b.live() || !b.main()) return j;
    const Values& s = *b.main();
    j["t_ns"] = num(s, "t_ns");
    j["q"] = {num(s, "q1"), num(s, "q2"), num(s, "q3")};
    j["q_spread"] = num(s, "q_spread");
    j["contact"] = bits(s, "contact");
    j["f"] = {num(s, "f1"), num(s, "f2"), num(s, "f3")};
    return j;
}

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

const char* link_state_name(double s) { return s == 1.0 ? "up" : s == 2.0 ? "lost" : s == 0.0 ? "down" : "?"; }

}  // namespace

Station::Station(StationOptions o, Assets assets)
    : options_(std::move(o)), assets_(std::move(assets)), master_(options_.master, "master"), slave_(options_.slave, "slave"),
      commands_({options_.master, options_.slave}) {}

json Station::config_json() const {
    return {{"force_full_scale_n", kFullScaleN}, {"marks_n", {kPreContactMaxN, kGraspMaxN}},
            {"camera", options_.camera_url.empty() ? json() : json(options_.camera_url)}, {"rate_hz", options_.rate_hz},
            {"boxes", {{"master", options_.master}, {"slave", options_.slave}}}, {"version", 1},
            {"answers", options_.answers_from_buttons ? json({{"from", "buttons"}, {"first", options_.first_button}, {"second", options_.second_button}})
                                                      : json({{"from", "page"}})}};
}

json Station::frame_json() const {
    json j = {{"type", "frame"}, {"seq", stats.frames}, {"t_unix_ns", unix_ns()}, {"master", master_json(master_)},
              {"slave", slave_json(slave_)}};
    json link = {{"state", "unknown"}};
    const BoxView& lb = master_.live() ? master_ : slave_;
    if (lb.live() && lb.link())
        if (const double* s = lb.link()->get("state")) link = {{"state", link_state_name(*s)}, {"rtt_mean_us", num(*lb.link(), "rtt_mean_us")}};
    if (!master_.live() && !slave_.live()) link["state"] = "no box";
    j["link"] = link;
    // the mapping the master ran at its newest sample; a box of an older build: its last acknowledgement's
    const json& ran = j["master"].contains("mapping") ? j["master"]["mapping"] : json();
    j["mapping"] = !ran.is_null() ? ran : master_.last_ack() ? json(master_.last_ack()->variable_mapping ? "variable" : "constant") : json();
    json acks = json::object();
    if (master_.last_ack()) acks["master"] = ack_json(*master_.last_ack());
    if (slave_.last_ack()) acks["slave"] = ack_json(*slave_.last_ack());
    j["last_ack"] = acks;
    j["session"] = session_ ? json({{"dir", session_->dir()}, {"trials", session_->summary()["trials"]}, {"procedure", procedure_json()}})
                            : json();
    j["station"] = {{"clients", clients_.size()}, {"frames_dropped", stats.frames_dropped}};
    return j;
}

void Station::record_acks(const std::string& box, const std::vector<ipc::command::CommandAck>& acks) {
    commands_.on_acks(box, acks);
    if (session_)
        for (const auto& a : acks) session_->log_event({{"event", "ack"}, {"ack", ack_json(a)}});
}

void Station::tick(double now_s) {
    now_s_ = now_s;
    const bool master_was_live = master_.live();
    record_acks("master", master_.poll(now_s));
    record_acks("slave", slave_.poll(now_s));
    commands_.expire(now_s);
    if (const std::uint32_t pressed = master_.take_pressed()) button_answer(pressed);
    if (!master_was_live) asked_status_ = false;
    // The mapping is known from the box's last acknowledgement: ask once if it holds none yet.
    if (master_.live() && !master_.last_ack() && !asked_status_) {
        asked_status_ = true;
        CommandRequest status{"master", ipc::command::Kind::status, 0.0, {}, "status"};
        commands_.submit(status, now_s, [](int, json) {});
    }
    ++stats.frames;
    const json frame = frame_json();
    std::string text = json_text(frame);
    text.pop_back();  // the closing brace: each client adds its own counters (Client::push_frame)
    last_frame_ = std::make_shared<const std::string>(std::move(text));
    const auto sample = foxglove::make_sample(frame, static_cast<std::uint64_t>(unix_ns()));
    for (Client* c : clients_) c->push_frame(last_frame_, sample);
}

void Station::command(const json& j, std::function<void(int, json)> done) {
    CommandRequest r;
    std::string why;
    if (!parse_command(j, &r, &why)) return done(400, {{"error", why}});
    if (session_) session_->log_event({{"event", "command"}, {"box", r.box}, {"text", r.text}});
    Station* self = this;
    commands_.submit(r, now_s_, [self, done = std::move(done)](int status, json answer) {
        if (self->session_) self->session_->log_event({{"event", "answer"}, {"status", status}, {"answer", answer}});
        done(status, std::move(answer));
    });
}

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

void Station::handle(const std::string& method, const std::string& path, const std::string& body, Reply reply) {
    ++stats.http_requests;
    const Reply counted = [this, reply = std::move(reply)](Answer a) {
        if (a.status >= 400) ++stats.http_errors;
        reply(std::move(a));
    };
    const bool get = method == "GET", post = method == "POST";
    static const char* const kPosts[] = {"/api/command", "/api/session/start", "/api/session/trial", "/api/session/next",
                                         "/api/session/answer", "/api/session/end"};
    for (const char* p : kPosts)
        if (path == p) {
            if (!post) return counted(error_answer(405, path + " takes POST with a JSON body"));
            if (path == "/api/command") {
                const json j = json::parse(body, nullptr, false);
                if (j.is_discarded()) return counted(error_answer(400, "malformed JSON in the request body"));
                return command(j, [counted](int status, json a) { counted(json_answer(static_cast<unsigned>(status), a)); });
            }
            Reply r = counted;
            return session_route(path, body, r);
        }
    if (!get) return counted(error_answer(405, method + " " + path + ": only GET here"));
    if (path == "/api/state") return counted({200, "application/json", last_frame_ ? *last_frame_ + "}" : json_text(frame_json())});
    if (path == "/api/config") return counted(json_answer(200, config_json()));
    if (path == "/api/stats") return counted(json_answer(200, stats.to_json()));
    if (path == "/api/session") {
        json sj = session_ ? session_->summary() : json();
        if (session_) sj["procedure"] = procedure_json();
        return counted(json_answer(200, sj));
    }
    if (const Asset* a = assets_.find(path)) return counted({200, a->content_type, a->body});
    counted(error_answer(404, "no such page: " + path + " (pages: " + assets_.names() +
                                  "; api: /api/state, /api/config, /api/stats, /api/session, POST /api/command, "
                                  "POST /api/session/{start,next,answer,trial,end}; WebSocket: /ws)"));
}

void Station::on_message(Client& c, const std::string& text) {
    const json j = json::parse(text, nullptr, false);
    const auto bad = [&](const std::string& why) {
        ++stats.ws_bad_messages;
        c.send_text(json_text({{"type", "error"}, {"error", why}}));
    };
    if (j.is_discarded()) return bad("malformed JSON: the message is not JSON");
    if (!j.is_object() || !j.contains("type") || !j["type"].is_string())
        return bad("a message is a JSON object with a \"type\": \"command\" or \"ping\"");
    const std::string type = j["type"];
    if (type == "ping") return c.send_text(R"({"type":"pong"})");
    if (type != "command") return bad("unknown message type '" + type + "' (\"command\" or \"ping\")");
    // The client may be gone when the box answers: answers go to it only while it is registered.
    Client* who = &c;
    command(j, [this, who](int status, json a) {
        if (!clients_.count(who)) return;
        a["type"] = "answer";
        a["status"] = status;
        who->send_text(json_text(a));
    });
}

}  // namespace teleop::station
