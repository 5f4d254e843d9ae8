#include "tools/station/box_view.hpp"

#include <cstring>

namespace teleop::station {

std::optional<std::uint32_t> as_u32(double v) {
    if (!(v >= 0.0 && v <= 4294967295.0)) return std::nullopt;
    return static_cast<std::uint32_t>(v);
}

const double* Values::get(const std::string& name) const {
    for (const auto& [n, v] : fields)
        if (n == name) return &v;
    return nullptr;
}

BoxView::BoxView(std::string segment, std::string main_channel)
    : segment_(std::move(segment)), main_name_(std::move(main_channel)) {}

void BoxView::close(const std::string& why) {
    main_ch_.reset(), link_ch_.reset(), ack_ch_.reset();
    reader_.reset();
    main_.reset(), link_.reset();
    buttons_ = nullptr;
    status_ = why;
}

void BoxView::open(double now_s) {
    next_open_s_ = now_s + 1.0;
    auto r = ipc::SegmentReader::open(segment_);
    if (!r) { status_ = r.error(); return; }
    if (r.value().writer_state() != ipc::WriterState::live) {
        status_ = segment_ + ": its teleopd is not running";
        return;
    }
    reader_.emplace(std::move(r.value()));
    const auto channel = [&](const char* name, ipc::ChannelCursor::Start from) -> std::optional<Channel> {
        auto c = reader_->cursor(name, from);
        if (!c) return std::nullopt;
        Channel ch{c.value(), {}};
        ch.buf.resize(ch.cursor.spec().effective_sample_bytes());
        return ch;
    };
    main_ch_ = channel(main_name_.c_str(), ipc::ChannelCursor::Start::latest);
    link_ch_ = channel("link", ipc::ChannelCursor::Start::latest);
    // From the oldest: the last acknowledgement still held tells the mapping before any command of ours.
    ack_ch_ = channel("command", ipc::ChannelCursor::Start::oldest);
    if (ack_ch_ && ack_ch_->cursor.spec().effective_sample_bytes() != sizeof(ipc::command::CommandAck)) ack_ch_.reset();
    if (!main_ch_) {
        close(segment_ + ": has no \"" + main_name_ + "\" channel (is it the other box?)");
        return;
    }
    buttons_ = main_ch_->cursor.spec().find("buttons");
    held_known_ = false;
    status_ = "live";
}

std::optional<Values> BoxView::drain(Channel& c, const ipc::FieldSpec* watch, std::uint32_t* watched, std::uint32_t* edges) {
    bool got = false;
    while (c.cursor.next(c.buf.data()) == ipc::ChannelCursor::Poll::sample) {
        if (watch) {
            const std::uint32_t now = as_u32(ipc::field_value(*watch, c.buf.data())).value_or(0u);  // nonsense: nothing held
            *edges |= now & ~*watched;
            *watched = now;
        }
        got = true;
    }
    if (!got) return std::nullopt;
    Values v;
    for (const ipc::FieldSpec& f : c.cursor.spec().fields) v.fields.emplace_back(f.name, ipc::field_value(f, c.buf.data()));
    return v;
}

std::vector<ipc::command::CommandAck> BoxView::poll(double now_s) {
    std::vector<ipc::command::CommandAck> acks;
    if (!reader_) {
        if (now_s >= next_open_s_) open(now_s);
        if (!reader_) return acks;
    }
    if (now_s >= next_check_s_) {
        next_check_s_ = now_s + 1.0;
        const ipc::WriterState s = reader_->writer_state();
        if (s != ipc::WriterState::live) {
            close(segment_ + ": " + ipc::writer_state_name(s));
            next_open_s_ = now_s;  // a replaced segment is followed at once
            return acks;
        }
    }
    std::uint32_t edges = 0;
    if (auto v = drain(*main_ch_, buttons_, &held_, &edges)) {
        main_ = std::move(v);
        if (held_known_) pressed_ |= edges;  // the first drain after opening only learns what is held
        held_known_ = buttons_ != nullptr;
    }
    if (link_ch_)
        if (auto v = drain(*link_ch_)) link_ = std::move(v);
    if (ack_ch_) {
        ipc::command::CommandAck a{};
        while (ack_ch_->cursor.next(&a) == ipc::ChannelCursor::Poll::sample) acks.push_back(a);
        if (!acks.empty()) last_ack_ = acks.back();
    }
    lost_ = main_ch_->cursor.lost();
    return acks;
}

}  // namespace teleop::station
