// Query objects (GL 4.6 §4.2 and §4.3): occlusion, primitive and timer
// queries become QUERY packets, so that the GPU model counts what each one
// brackets and times it; a readback (glGetQueryObject*) carries the value the
// capture's own GL returned, so the report can set the two side by side.

#include "driver/driver.hpp"

#include "common/error.hpp"

namespace gpusim::driver {

namespace {

using gcs::QueryPkt;
using gcs::QueryTarget;

// A target glBeginQuery takes: any but GL_TIMESTAMP, which only glQueryCounter does.
bool begin_target(uint32_t t) {
    return gcs::query_target_name(t) && QueryTarget(t) != QueryTarget::Timestamp;
}

constexpr uint32_t kTransformFeedbackPrimitivesWritten = 0x8C88;
constexpr uint32_t kQueryResult = 0x8866;

}  // namespace

void Driver::gl_gen_queries(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    // glCreateQueries(target, n, ids) names the target; glGenQueries(n, ids) does not.
    const bool create = g.entry == "glCreateQueries";
    const uint32_t target = create ? g.u(0) : 0;
    for (int64_t n : g.ints(create ? 2 : 1))
        if (n > 0) c->queries.try_emplace(uint32_t(n), target);
}

void Driver::gl_delete_queries(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    for (int64_t n : g.ints(1)) {
        for (auto it = c->active_queries.begin(); it != c->active_queries.end(); ++it)
            if (it->second == uint32_t(n)) {
                // §4.2: deleting an active query ends it.
                emit(QueryPkt{g.call.no, uint32_t(n), it->first, QueryPkt::End, 0});
                c->active_queries.erase(it);
                break;
            }
        c->queries.erase(uint32_t(n));
    }
}

void Driver::gl_begin_query(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const bool indexed = g.entry == "glBeginQueryIndexed";
    const uint32_t target = g.u(0), id = g.u(indexed ? 2 : 1);
    if (indexed && g.u(1) != 0) {
        if (QueryTarget(target) == QueryTarget::PrimitivesGenerated ||
            target == kTransformFeedbackPrimitivesWritten)
            return g.unsupported("a query of vertex stream " + std::to_string(g.u(1)) +
                                 " (the model's geometry shaders emit stream 0 only)");
        return g.gl_error("a non-zero index for a query target without streams (§4.2)");
    }
    if (target == kTransformFeedbackPrimitivesWritten)
        return g.unsupported(
            "GL_TRANSFORM_FEEDBACK_PRIMITIVES_WRITTEN: the driver has no transform feedback");
    if (!begin_target(target)) return g.gl_error("an unknown query target");
    if (c->active_queries.count(target)) return g.gl_error("a query of the target is active");
    auto q = c->queries.find(id);
    if (id == 0 || q == c->queries.end())
        return g.gl_error("not a name returned by glGenQueries (§4.2)");
    if (q->second && q->second != target)
        return g.gl_error("the query object was made for another target");
    for (const auto& [t, active] : c->active_queries)
        if (active == id) return g.gl_error("the query object is active");
    q->second = target;
    c->active_queries[target] = id;
    emit(QueryPkt{g.call.no, id, target, QueryPkt::Begin, 0});
}

void Driver::gl_end_query(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const bool indexed = g.entry == "glEndQueryIndexed";
    const uint32_t target = g.u(0);
    if (indexed && g.u(1) != 0) return g.gl_error("no query of that index is active");
    auto it = c->active_queries.find(target);
    if (it == c->active_queries.end()) return g.gl_error("no query of the target is active");
    emit(QueryPkt{g.call.no, it->second, target, QueryPkt::End, 0});
    c->active_queries.erase(it);
}

void Driver::gl_query_counter(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const uint32_t id = g.u(0), target = g.u(1);
    if (QueryTarget(target) != QueryTarget::Timestamp)
        return g.gl_error("a target other than GL_TIMESTAMP");
    auto q = c->queries.find(id);
    if (id == 0 || q == c->queries.end())
        return g.gl_error("not a name returned by glGenQueries (§4.2)");
    for (const auto& [t, active] : c->active_queries)
        if (active == id) return g.gl_error("the query object is active");
    if (q->second && q->second != target)
        return g.gl_error("the query object was made for another target");
    q->second = target;
    emit(QueryPkt{g.call.no, id, target, QueryPkt::Counter, 0});
}

void Driver::gl_get_query_object(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const uint32_t id = g.u(0), pname = g.u(1);
    if (!c->queries.count(id)) return g.gl_error("not a query object");
    // A NO_WAIT read of a result not yet available leaves params as they
    // were, so what the capture shows there may be no result at all: only
    // GL_QUERY_RESULT reads are set beside the model's.
    if (pname != kQueryResult) return;
    const std::vector<int64_t> v = g.ints(2);
    if (v.empty()) return;
    emit(QueryPkt{g.call.no, id, 0, QueryPkt::Readback, uint64_t(v[0])});
}

void Driver::register_queries() {
    auto& h = handlers;
    h["glGenQueries"] = &Driver::gl_gen_queries;
    h["glCreateQueries"] = &Driver::gl_gen_queries;
    h["glDeleteQueries"] = &Driver::gl_delete_queries;
    h["glBeginQuery"] = &Driver::gl_begin_query;
    h["glBeginQueryIndexed"] = &Driver::gl_begin_query;
    h["glEndQuery"] = &Driver::gl_end_query;
    h["glEndQueryIndexed"] = &Driver::gl_end_query;
    h["glQueryCounter"] = &Driver::gl_query_counter;
    h["glGetQueryObjectiv"] = &Driver::gl_get_query_object;
    h["glGetQueryObjectuiv"] = &Driver::gl_get_query_object;
    h["glGetQueryObjecti64v"] = &Driver::gl_get_query_object;
    h["glGetQueryObjectui64v"] = &Driver::gl_get_query_object;
}

}  // namespace gpusim::driver
