#include "app/report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "common/error.hpp"
#include "gpu/cache/cache_module.hpp"
#include "gpu/memory/memory_controller.hpp"
#include "gpu/shader_core/shader_core.hpp"
#include "gpu/texture/texture_unit.hpp"

namespace gpusim::app {

using gpu::Client;
using gpu::kClients;
using gpu::Tick;
using nlohmann::json;

json counters_json(const func::Counters& c) {
    json j = json::object();
    c.each([&](std::string_view name, std::string_view, std::string_view, uint64_t v) {
        j[std::string(name)] = v;
    });
    return j;
}

json counter_definitions() {
    json j = json::object();
    func::Counters{}.each(
        [&](std::string_view name, std::string_view unit, std::string_view desc, uint64_t) {
            j[std::string(name)] = {{"unit", unit}, {"description", desc}};
        });
    return j;
}

static std::string mode_name(uint32_t m) {
    static const char* names[] = {"GL_POINTS",      "GL_LINES",     "GL_LINE_LOOP",
                                  "GL_LINE_STRIP",  "GL_TRIANGLES", "GL_TRIANGLE_STRIP",
                                  "GL_TRIANGLE_FAN"};
    return m < 7 ? names[m] : fmt::format("0x{:x}", m);
}

json statistic_definitions(const gpu::Gpu& g);
json timing_json(const gpu::Gpu& g, const gpu::Interval& iv, bool full);

// `text` (a value dumped with indent 1) as it reads `depth` levels down:
// every line after the first indented by `depth` more.
static void append_nested(std::string& out, const std::string& text, size_t depth) {
    for (char c : text) {
        out += c;
        if (c == '\n') out.append(depth, ' ');
    }
}

std::string EntryText::str() const {
    std::string out;
    size_t from = 0;
    for (const Later& l : later) {
        out.append(text, from, l.at - from);
        append_nested(out, (l.make ? l.make() : l.value).dump(1), l.indent);
        from = l.at;
    }
    out.append(text, from);
    return out;
}

namespace {

// JSON text laid out as nlohmann's dump(1) lays it out, so that an entry
// written this way reads the same as one dumped from a json value: one
// space per level, members in the order written (the caller writes them
// sorted by name, as nlohmann's objects keep them), every line `base`
// spaces further in. Building the report's largest parts (a frame's draws:
// 18,000 of them on a 100-frame capture) as text skips making a json
// value of each and taking it apart again.
class JsonText {
  public:
    // `deferred`: values given as json are dumped (and those given by a
    // function made) later, by EntryText::str (on the report's own thread),
    // not here.
    JsonText(EntryText& out, size_t base, bool deferred)
        : out_(out.text), entry_(out), base_(base), deferred_(deferred) {}
    JsonText& key(std::string_view k) {
        element();
        string(k);
        out_ += ": ";
        return *this;
    }
    void string(std::string_view v) {
        // Escaped as nlohmann escapes it; names and levels need none.
        for (char c : v)
            if (c == '"' || c == '\\' || static_cast<unsigned char>(c) < 0x20) {
                out_ += nlohmann::json(v).dump();
                return;
            }
        out_ += '"';
        out_ += v;
        out_ += '"';
    }
    // Before each array element.
    JsonText& item() {
        element();
        return *this;
    }
    void begin(char c) {
        out_ += c;
        open_.push_back(false);
    }
    void end(char c) {
        if (open_.back()) newline(open_.size() - 1);
        out_ += c;
        open_.pop_back();
    }
    void number(uint64_t v) { out_ += std::to_string(v); }
    void boolean(bool b) { out_ += b ? "true" : "false"; }
    void null() { out_ += "null"; }
    // Any value: dumped, its lines indented to this depth.
    void value(nlohmann::json j) {
        if (deferred_)
            entry_.later.push_back({out_.size(), base_ + open_.size(), std::move(j), {}});
        else
            text(j.dump(1));
    }
    // A value made by `make`, later if deferred.
    void later(std::function<nlohmann::json()> make) {
        if (deferred_)
            entry_.later.push_back({out_.size(), base_ + open_.size(), nullptr, std::move(make)});
        else
            text(make().dump(1));
    }
    // Text already dumped with indent 1 at depth 0.
    void text(const std::string& t) { append_nested(out_, t, base_ + open_.size()); }

  private:
    void element() {
        if (open_.back()) out_ += ',';
        open_.back() = true;
        newline(open_.size());
    }
    void newline(size_t depth) {
        out_ += '\n';
        out_.append(base_ + depth, ' ');
    }
    std::string& out_;
    EntryText& entry_;
    size_t base_;
    bool deferred_;
    std::vector<bool> open_;  // per open object or array: whether it has an element yet
};

// Counters' members in nlohmann's order (by name), for counters_text: each
// one's name and place in Counters::each's order.
const std::vector<std::pair<std::string, size_t>>& counter_order() {
    static const std::vector<std::pair<std::string, size_t>> order = [] {
        std::vector<std::pair<std::string, size_t>> o;
        func::Counters{}.each([&](std::string_view name, std::string_view, std::string_view,
                                  uint64_t) { o.emplace_back(std::string(name), o.size()); });
        std::sort(o.begin(), o.end());
        return o;
    }();
    return order;
}

// counters_json(c), as text.
void counters_text(JsonText& w, const func::Counters& c) {
    std::array<uint64_t, 256> values;
    size_t n = 0;
    c.each([&](std::string_view, std::string_view, std::string_view, uint64_t v) {
        if (n == values.size()) throw std::logic_error("counters_text: more counters than room");
        values[n++] = v;
    });
    w.begin('{');
    for (const auto& [name, i] : counter_order()) w.key(name).number(values[i]);
    w.end('}');
}

}  // namespace

// One frame's entry of the report (its draws and queries only `with_draws`),
// as text laid out as its json value's dump(1) would be, `base` spaces in.
// `reps` keeps the timing entry of each representative frame, which every
// frame estimated from it repeats (97 times on a 100-frame capture).
static void frame_text(EntryText& out, size_t base, bool deferred, const func::FrameRecord& f,
                       const func::FunctionalGpu& gpu, const gpu::Gpu* timing, bool with_draws,
                       FrameTimings& reps) {
    const bool timed = timing && f.index < timing->frames().size();
    JsonText w(out, base, deferred);
    w.begin('{');
    // The members by name, as a json object orders them.
    w.key("counters");
    // A frame timing-only sampling did not render has no functional counters.
    if (f.rendered)
        counters_text(w, f.totals);
    else
        w.null();
    w.key("draws").begin('[');
    for (size_t i = f.first_draw; with_draws && i < f.first_draw + f.num_draws; ++i) {
        const auto& d = gpu.draws()[i];
        w.item().begin('{');
        w.key("call").number(uint64_t(d.call_no));
        w.key("count").number(uint64_t(d.count));
        w.key("counters");
        if (d.rendered)
            counters_text(w, d.counters);
        else
            w.null();
        w.key("early_z").boolean(d.early_z);
        w.key("instances").number(uint64_t(d.instances));
        const char* level = "functional";
        const gpu::Interval* iv = nullptr;  // a simulated draw's, for its timing entry
        if (timing && i < timing->draws().size()) {
            const gpu::Interval& v = timing->draws()[i];
            if (v.simulated()) iv = &v;
            level = gpu::level_name(v.level);
        }
        w.key("level").string(level);
        w.key("mode").string(mode_name(d.mode));
        w.key("program").number(uint64_t(d.program));
        w.key("timing");
        if (!iv) {
            w.null();
        } else {
            // Built from a copy of the draw's figures (the run lets go of
            // them once this frame is written) by the report's thread: it
            // reads only the timing model's definitions, which do not change
            // while it runs.
            w.later([g = timing, iv = *iv] {
                json jt = timing_json(*g, iv, false);
                if (iv.level != gpu::Level::Estimated)
                    jt["own_core_cycles"] = g->context().core.cycle_of(iv.own);
                if (iv.from >= 0) jt["estimated_from_draw"] = iv.from;
                if (iv.level == gpu::Level::Estimated) jt["scale"] = iv.scale;
                return jt;
            });
        }
        w.end('}');
    }
    w.end(']');
    w.key("height").number(uint64_t(f.height));
    w.key("index").number(uint64_t(f.index));
    const char* level = "functional";
    std::string timing_text = "null";
    if (timed) {
        const gpu::Interval& iv = timing->frames()[f.index];
        const bool estimated = iv.level == gpu::Level::Estimated;
        if (estimated && iv.from >= 0) {
            // Every frame estimated from one representative has the same entry.
            auto it = reps.find(iv.from);
            if (it == reps.end()) {
                json jt = timing_json(*timing, timing->frames()[size_t(iv.from)], true);
                jt["estimated_from_frame"] = iv.from;
                it = reps.emplace(iv.from, jt.dump(1)).first;
            }
            timing_text = it->second;
        } else {
            json jt = timing_json(*timing, iv, true);
            if (estimated) jt["estimated_from_frame"] = iv.from;
            timing_text = jt.dump(1);
        }
        level = gpu::level_name(iv.level);
    }
    w.key("level").string(level);
    w.key("present_call").number(uint64_t(f.present_call));
    // The queries that ended in the frame, and the program's readbacks.
    json queries = json::array();
    json readbacks = json::array();
    for (size_t i = f.first_query; with_draws && i < f.first_query + f.num_queries; ++i) {
        const func::QueryRecord& q = gpu.queries()[i];
        const char* name = gcs::query_target_name(q.target);
        json jq = {{"number", q.number},
                   {"id", q.id},
                   {"target", name ? json(name) : json(q.target)},
                   {"begin_call", q.begin_call},
                   {"end_call", q.end_call}};
        using gcs::QueryTarget;
        const bool timer = QueryTarget(q.target) == QueryTarget::TimeElapsed ||
                           QueryTarget(q.target) == QueryTarget::Timestamp;
        if (!timer && !q.counted) {
            // It bracketed draws that were not run (timing-only sampling).
            jq["result"] = nullptr;
            queries.push_back(std::move(jq));
            continue;
        }
        switch (QueryTarget(q.target)) {
            case QueryTarget::AnySamplesPassed:
            case QueryTarget::AnySamplesPassedConservative:
                jq["result"] = q.count ? 1 : 0;
                break;
            case QueryTarget::TimeElapsed:
            case QueryTarget::Timestamp: {
                // Simulated nanoseconds: the time elapsed, or the time
                // since the run began.
                jq["result"] = nullptr;
                const auto t = timing ? timing->query_time(q.number) : std::nullopt;
                if (t)
                    jq["result"] =
                        (QueryTarget(q.target) == QueryTarget::Timestamp ? t->second
                                                                         : t->second - t->first) /
                        1000000;
                break;
            }
            default:
                jq["result"] = q.count;
        }
        queries.push_back(std::move(jq));
    }
    for (size_t i = 0; with_draws && i < f.readbacks.size(); ++i) {
        const func::QueryReadback& r = f.readbacks[i];
        readbacks.push_back({{"call", r.call_no},
                             {"id", r.id},
                             {"captured", r.captured},
                             {"query", r.query >= 0 ? json(r.query) : json(nullptr)}});
    }
    w.key("queries").value(std::move(queries));
    w.key("query_readbacks").value(std::move(readbacks));
    w.key("rendered").boolean(f.rendered);
    w.key("timing").text(timing_text);
    w.key("width").number(uint64_t(f.width));
    w.end('}');
}

static bool wanted_frame(const std::vector<uint32_t>& wanted, uint32_t index) {
    return wanted.empty() || std::find(wanted.begin(), wanted.end(), index) != wanted.end();
}

// Everything in the report but its frames.
static json report_head(const RunInfo& info, const func::FunctionalGpu& gpu,
                        const std::vector<uint32_t>& wanted, const gpu::Gpu* timing) {
    json r;
    r["schema"] = "gpusim-report";
    r["version"] = kReportVersion;
    r["trace"] = info.trace;
    r["fidelity"] = config::choice_name(info.fidelity);
    r["config"] = info.config;
    r["counter_definitions"] = counter_definitions();
    func::Counters total;
    for (const auto& f : gpu.frames())
        if (wanted_frame(wanted, f.index)) total.add(f.totals);
    r["totals"] = counters_json(total);
    r["timing"] = nullptr;
    r["statistic_definitions"] = nullptr;
    json sampling = {{"method", config::choice_name(info.sampling)}};
    if (timing) {
        r["statistic_definitions"] = statistic_definitions(*timing);
        r["timing"] = timing_json(*timing, timing->total(), true);
        if (info.sampling == config::Sampling::Frames) {
            sampling["detailed_frames"] = info.clusters.representatives;
            // The frame before each representative runs too, to warm the caches.
            json warm = json::array();
            const auto& of = info.clusters.representative;
            for (size_t r : info.clusters.representatives)
                if (r > 0 && of[r - 1] != int64_t(r - 1)) warm.push_back(r - 1);
            sampling["warmup_frames"] = warm;
            sampling["representative_of_frame"] = info.clusters.representative;
            sampling["estimated_error"] = info.clusters.estimated_error;
            sampling["error_basis"] =
                "relative spread, within each cluster, of the driver-level frame measures around "
                "the representative's";
            // Timing-only sampling: frames whose GPU work was skipped (no
            // image wanted, and nothing a rendered frame reads drawn).
            sampling["unrendered_frames"] = info.unrendered;
        } else if (info.sampling == config::Sampling::Draws) {
            const gpu::DrawTally& t = timing->draw_tally();
            sampling["simulated_draws"] = t.simulated;
            sampling["estimated_draws"] = t.estimated;
            sampling["estimated_error"] = t.estimated ? t.spread / double(t.estimated) : 0.0;
            sampling["error_basis"] =
                "mean |scale - 1| of the extrapolated draws: how far their functional work is from "
                "their representative's";
        }
    }
    r["sampling"] = sampling;
    r["blocks_built"] = timing ? json(timing->blocks_built()) : json::array();
    if (timing && timing->adaptive_choices()) {
        json a = json::array();
        for (const auto& c : *timing->adaptive_choices())
            a.push_back({{"draw", c.draw},
                         {"level", c.detailed ? "detailed" : "approximate"},
                         {"reason", c.reason}});
        r["adaptive"] = a;
    } else {
        r["adaptive"] = nullptr;
    }
    return r;
}

json make_report(const RunInfo& info, const func::FunctionalGpu& gpu,
                 const std::vector<uint32_t>& wanted, const gpu::Gpu* timing, bool with_draws) {
    json r = report_head(info, gpu, wanted, timing);
    json frames = json::array();
    FrameTimings reps;
    for (const auto& f : gpu.frames())
        if (wanted_frame(wanted, f.index)) {
            EntryText e;
            frame_text(e, 0, false, f, gpu, timing, with_draws, reps);
            frames.push_back(json::parse(e.text));
        }
    r["frames"] = std::move(frames);
    return r;
}

static std::string nested(const std::string& text, size_t depth) {
    std::string out;
    out.reserve(text.size() + text.size() / 16);
    append_nested(out, text, depth);
    return out;
}

// Whether frame `f`'s figures are final: at the functional level once it is
// presented; timed, once the timing model has ended it and, if it is
// estimated, ended its representative.
static bool frame_final(const func::FunctionalGpu& gpu, const gpu::Gpu* timing, size_t f) {
    if (f >= gpu.frames().size()) return false;
    if (!timing) return true;
    const auto& tf = timing->frames();
    if (f >= tf.size()) return false;
    const gpu::Interval& iv = tf[f];
    return iv.level != gpu::Level::Estimated || iv.from < 0 || size_t(iv.from) < tf.size();
}

ReportStream::ReportStream(std::string path, std::vector<uint32_t> wanted, bool background)
    : path_(std::move(path)),
      frames_path_(path_ + ".frames"),
      wanted_(std::move(wanted)),
      jobs_(std::make_unique<Background>(background, 8)) {
    frames_.open(frames_path_, std::ios::binary | std::ios::trunc);
    if (!frames_) fail("{}: cannot create the file", frames_path_);
}

ReportStream::~ReportStream() {
    jobs_.reset();  // the entries queued are written first
    frames_.close();
    std::error_code ec;
    std::filesystem::remove(frames_path_, ec);
}

ReportStream::Written ReportStream::write_ready(const func::FunctionalGpu& gpu,
                                                const gpu::Gpu* timing) {
    for (; frame_final(gpu, timing, next_); ++next_) {
        const func::FrameRecord& f = gpu.frames()[next_];
        if (!wanted_frame(wanted_, f.index)) continue;
        // Made here (it reads the records released once this returns);
        // its draws' timing serialized and the entry written by the jobs.
        EntryText e;
        e.text = any_ ? ",\n  " : "[\n  ";
        frame_text(e, 2, true, f, gpu, timing, true, rep_timing_);
        jobs_->run([this, e = std::move(e)] {
            frames_ << e.str();
            if (!frames_) fail("{}: error while writing", frames_path_);
        });
        any_ = true;
    }
    if (next_ == 0) return {};
    const func::FrameRecord& last = gpu.frames()[next_ - 1];
    return {last.first_draw + last.num_draws, last.first_query + last.num_queries};
}

void ReportStream::finish(const RunInfo& info, const func::FunctionalGpu& gpu,
                          const gpu::Gpu* timing) {
    write_ready(gpu, timing);
    if (next_ != gpu.frames().size())
        fail("{}: frame {} has no final figures at the end of the run", path_, next_);
    jobs_->finish();
    frames_.close();
    if (!frames_) fail("{}: error while writing", frames_path_);
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    if (!out) fail("{}: cannot create the file", path_);
    json head = report_head(info, gpu, wanted_, timing);
    head["frames"] = nullptr;  // its place among the keys, which are sorted
    out << "{";
    bool first = true;
    for (const auto& [key, value] : head.items()) {
        out << (first ? "\n " : ",\n ") << json(key).dump() << ": ";
        first = false;
        if (key != "frames") {
            out << nested(value.dump(1), 1);
            continue;
        }
        std::ifstream in(frames_path_, std::ios::binary);
        if (!in) fail("{}: cannot read the file back", frames_path_);
        if (any_) out << in.rdbuf();
        out << (any_ ? "\n ]" : "[]");
    }
    out << (first ? "}" : "\n}") << "\n";
    if (!out) fail("{}: error while writing", path_);
    std::error_code ec;
    std::filesystem::remove(frames_path_, ec);
}

void write_report(const std::string& path, const RunInfo& info, const func::FunctionalGpu& gpu,
                  const std::vector<uint32_t>& wanted, const gpu::Gpu* timing) {
    ReportStream s(path, wanted);
    s.finish(info, gpu, timing);
}

void write_json(const std::string& path, const json& j) {
    std::ofstream out(path);
    if (!out) fail("{}: cannot create the file", path);
    out << j.dump(1) << "\n";
    if (!out) fail("{}: error while writing", path);
}

}  // namespace gpusim::app

namespace gpusim::app {

using gpu::Client;
using gpu::kClients;
using gpu::Tick;
using nlohmann::json;

json timing_json(const gpu::Gpu& g, const gpu::Interval& iv, bool full) {
    const auto& ctx = g.context();
    const gpu::GpuStats& st = g.stats();
    const Tick span = iv.end - iv.start;
    json j;
    j["core_cycles"] = ctx.core.cycle_of(span);
    j["memory_cycles"] = ctx.mem.cycle_of(span);
    j["time_ns"] = double(span) / 1e6;
    // Blocks: busy, stalls by cause, idle; groups of like blocks averaged.
    struct Agg {
        double busy = 0, idle = 0, total = 0;
        std::map<std::string, double> stall;
        int n = 0;
        bool cache = false;
    };
    std::map<std::string, Agg> groups;
    std::vector<std::string> order;
    json blocks = json::object();
    for (const auto& b : ctx.blocks) {
        const uint64_t total = b.clock->cycle_of(span);
        const uint64_t busy = iv[b.busy];
        uint64_t stalled = 0;
        json stall = json::object();
        for (size_t c = 0; c < b.causes.size(); ++c) {
            const uint64_t s = iv[b.stalls[c]];
            stall[b.causes[c]] = s;
            stalled += s;
        }
        const uint64_t idle = total > busy + stalled ? total - busy - stalled : 0;
        if (full)
            blocks[b.name] = {{"busy", busy},
                              {"stall", stall},
                              {"idle", idle},
                              {"utilisation", total ? double(busy) / double(total) : 0.0}};
        if (!groups.count(b.group)) order.push_back(b.group);
        Agg& a = groups[b.group];
        a.busy += double(busy);
        a.idle += double(idle);
        a.total += double(total);
        for (size_t c = 0; c < b.causes.size(); ++c)
            a.stall[b.causes[c]] += double(iv[b.stalls[c]]);
        ++a.n;
        a.cache = b.cache;
    }
    json agg = json::object();
    std::string bottleneck;
    double best = -1;
    for (const auto& name : order) {
        const Agg& a = groups[name];
        json stall = json::object();
        for (const auto& [c, x] : a.stall) stall[c] = uint64_t(x / a.n + 0.5);
        const double util = a.total > 0 ? a.busy / a.total : 0.0;
        agg[name] = {{"busy", uint64_t(a.busy / a.n + 0.5)},
                     {"stall", stall},
                     {"idle", uint64_t(a.idle / a.n + 0.5)},
                     {"utilisation", util},
                     {"units", a.n}};
        // A cache's busy port is not a pipeline stage that limits the frame.
        if (!a.cache && util > best) {
            best = util;
            bottleneck = name;
        }
    }
    j["blocks"] = agg;
    if (full) j["units"] = blocks;
    j["bottleneck"] = bottleneck;

    // Shader instructions by class and occupancy.
    json instr = json::object();
    uint64_t resident = 0, core_cycles = 0;
    for (size_t c = 0; c < isa::kNumClasses; ++c) {
        uint64_t n = 0;
        for (const gpu::ShaderCoreStats* core : st.cores) n += iv[core->instructions[c]];
        instr[isa::class_name(isa::OpClass(c))] = n;
    }
    for (const gpu::ShaderCoreStats* core : st.cores) {
        resident += iv[core->resident_warp_cycles];
        core_cycles += ctx.core.cycle_of(span);
    }
    j["shader"] = {{"instructions", instr},
                   {"occupancy", core_cycles ? double(resident) / double(core_cycles) /
                                                   double(g.params().core.warps)
                                             : 0.0}};

    // Bandwidth per client at each level.
    json l1 = json::object(), l2 = json::object(), dram = json::object(), hits = json::object();
    uint64_t dram_bytes = 0;
    std::map<std::string, std::pair<uint64_t, uint64_t>> hit_by_cache;  // lookups, hits
    for (const gpu::GpuStats::Cache& cache : st.caches) {
        auto& p = hit_by_cache[cache.group];
        for (size_t c = 0; c < kClients; ++c) {
            const gpu::CacheClientStats& cs = cache.stats->client[c];
            const std::string client = gcs::client_name(Client(c));
            const uint64_t d = iv[cs.bytes];
            json& lvl = cache.l1 ? l1 : l2;
            if (d) lvl[client] = lvl.value(client, uint64_t(0)) + d;
            p.first += iv[cs.lookups];
            p.second += iv[cs.hits];
        }
    }
    for (size_t c = 0; c < kClients; ++c) {
        const std::string client = gcs::client_name(Client(c));
        for (const auto& [counter, what] : {std::pair{&st.dram->client[c].read_bytes, "read"},
                                            std::pair{&st.dram->client[c].write_bytes, "write"}}) {
            const uint64_t d = iv[*counter];
            if (!d) continue;
            dram[client][what] = d;
            dram_bytes += d;
        }
    }
    for (const auto& [k, p] : hit_by_cache)
        if (p.first) hits[k] = double(p.second) / double(p.first);
    const double secs = double(span) * 1e-15;
    const dram::Params& dp = g.dram();
    j["bandwidth"] = {{"l1_bytes", l1},
                      {"l2_bytes", l2},
                      {"dram_bytes", dram},
                      {"hit_rates", hits},
                      {"dram_row_hits", iv[st.dram->row_hits]},
                      {"dram_row_misses", iv[st.dram->row_misses]},
                      {"dram_row_conflicts", iv[st.dram->row_conflicts]},
                      {"dram_refreshes", iv[st.dram->refreshes]},
                      {"dram_achieved_gbps", secs > 0 ? double(dram_bytes) / secs / 1e9 : 0.0},
                      {"dram_peak_gbps", dp.org.peak_gbps()}};
    // The texture units by filter mode.
    json tex = json::object();
    for (size_t m = 0; m < 4; ++m) {
        uint64_t texels = 0, probes = 0, lines = 0, hits1 = 0, misses = 0, l2b = 0;
        for (const gpu::TextureUnitStats* t : st.texture_units) {
            const gpu::TextureModeStats& ms = t->mode[m];
            texels += iv[ms.texels];
            probes += iv[ms.probes];
            lines += iv[ms.lines];
            hits1 += iv[ms.l1_hits];
            misses += iv[ms.l1_misses];
        }
        for (const gpu::GpuStats::Cache& cache : st.caches)
            if (cache.stats->texture_mode_fill_bytes[m].declared())
                l2b += iv[cache.stats->texture_mode_fill_bytes[m]];
        tex[func::filter_mode_name(func::FilterMode(m))] = {
            {"texels", texels},
            {"probes", probes},
            {"lines_requested", lines},
            {"l1_hits", hits1},
            {"l1_misses", misses},
            {"bytes_from_l2", l2b},
            {"bytes_from_dram", iv[st.dram->texture_mode_read_bytes[m]]}};
    }
    j["texture"] = tex;
    // The texture traffic by texel format: compressed formats move their
    // blocks, so their bytes are the compressed bytes.
    json formats = json::object();
    for (size_t f = 1; f < ctx.texture_formats.size(); ++f) {
        const auto& c = ctx.texture_formats[f];
        if (!c.texels.declared() || (!iv[c.texels] && !iv[c.lines])) continue;
        formats[std::string(gcs::format_info(gcs::Format(f)).name)] = {
            {"texels", iv[c.texels]},
            {"lines_requested", iv[c.lines]},
            {"l1_misses", iv[c.l1_misses]},
            {"bytes_from_l2", iv[c.l2_bytes]},
            {"bytes_from_dram", iv[c.dram_bytes]}};
    }
    j["texture_formats"] = formats;
    if (full) {
        // Every statistic that moved, by its name.
        json all = json::object();
        const auto& info = ctx.stats.info();
        for (size_t i = 0; i < info.size(); ++i)
            if (iv.after.size() > i && iv.after[i] != iv.before[i])
                all[info[i].name] = iv.after[i] - iv.before[i];
        j["statistics"] = all;
    }
    return j;
}

json statistic_definitions(const gpu::Gpu& g) {
    json j = json::object();
    for (const auto& s : g.context().stats.info())
        j[s.name] = {{"unit", s.unit}, {"description", s.description}};
    return j;
}

std::string summary_table(const json& r) {
    std::string out;
    if (!r.contains("timing") || r["timing"].is_null()) return out;
    const json& t = r["timing"];
    out += fmt::format("{:>5} {:>12} {:>10} {:>12} {:>7} {:>7} {:>7} {:>7} {:>7} {:>8}\n", "frame",
                       "core cycles", "time us", "bottleneck", "shader", "tex", "rop", "raster",
                       "dram", "DRAM GB/s");
    auto util = [](const json& b, const char* k) {
        return b.contains(k) ? fmt::format("{:.0f}%", b[k]["utilisation"].get<double>() * 100)
                             : std::string("-");
    };
    auto row = [&](const std::string& label, const json& x) {
        const json& b = x["blocks"];
        out += fmt::format("{:>5} {:>12} {:>10.1f} {:>12} {:>7} {:>7} {:>7} {:>7} {:>7} {:>8.2f}\n",
                           label, x["core_cycles"].get<uint64_t>(),
                           x["time_ns"].get<double>() / 1000.0, x["bottleneck"].get<std::string>(),
                           util(b, "shader"), util(b, "texture"), util(b, "rop"), util(b, "raster"),
                           util(b, "dram"), x["bandwidth"]["dram_achieved_gbps"].get<double>());
    };
    for (const json& f : r["frames"])
        if (f.contains("timing") && !f["timing"].is_null())
            row(std::to_string(f["index"].get<uint32_t>()) +
                    (f.value("level", "") == "estimated" ? "*" : ""),
                f["timing"]);
    row("total", t);
    if (r["sampling"].value("method", "none") != "none")
        out += fmt::format(
            "(* estimated from a representative; sampling: {}, estimated error {:.1f}%)\n",
            r["sampling"]["method"].get<std::string>(),
            100 * r["sampling"].value("estimated_error", 0.0));
    const json& bw = t["bandwidth"];
    out += "bytes by client:      L1           L2         DRAM read   DRAM write\n";
    for (size_t c = 0; c < kClients; ++c) {
        const std::string n = gcs::client_name(Client(c));
        const uint64_t a = bw["l1_bytes"].value(n, uint64_t(0)),
                       b = bw["l2_bytes"].value(n, uint64_t(0));
        uint64_t dr = 0, dw = 0;
        if (bw["dram_bytes"].contains(n)) {
            dr = bw["dram_bytes"][n].value("read", uint64_t(0));
            dw = bw["dram_bytes"][n].value("write", uint64_t(0));
        }
        if (a || b || dr || dw)
            out += fmt::format("  {:<10} {:>12} {:>12} {:>12} {:>12}\n", n, a, b, dr, dw);
    }
    out += fmt::format("DRAM: {:.2f} of {:.1f} GB/s peak; row hits {}, misses {}, conflicts {}\n",
                       bw["dram_achieved_gbps"].get<double>(), bw["dram_peak_gbps"].get<double>(),
                       bw["dram_row_hits"].get<uint64_t>(), bw["dram_row_misses"].get<uint64_t>(),
                       bw["dram_row_conflicts"].get<uint64_t>());
    return out;
}

}  // namespace gpusim::app
