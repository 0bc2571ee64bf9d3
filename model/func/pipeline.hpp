#pragma once

// The functional GPU: executes the command stream with no notion of time.
// Draws go through vertex fetch, the shader cores (vertex), primitive
// assembly, clipping and culling, the rasterizer, hierarchical and early Z,
// the shader cores (fragment) with the texture unit, and the ROP. The
// SystemC model runs these same stages; this class is the reference and
// the fast "functional" fidelity level.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <vector>

#include "common/record_log.hpp"
#include "func/counters.hpp"
#include "func/geometry.hpp"
#include "func/memory.hpp"
#include "func/png.hpp"
#include "func/raster.hpp"
#include "func/rop.hpp"
#include "func/tessellator.hpp"
#include "func/texture_unit.hpp"
#include "func/workers.hpp"
#include "gcs/registers.hpp"
#include "gcs/stream.hpp"
#include "isa/interpreter.hpp"
#include "shader/lower.hpp"

namespace gpusim::func {

struct DrawRecord {
    uint64_t call_no = 0;
    uint32_t frame = 0;
    uint32_t program = 0;
    uint32_t mode = 0, count = 0, instances = 1;
    bool early_z = false;
    // False in a frame timing-only sampling left unrendered: the draw was
    // not run and its counters are zero.
    bool rendered = true;
    Counters counters;
};

// A query object's result, once it has ended (GL 4.6 §4.2): what the
// draws between its BEGIN and END counted, numbered in the order queries
// ended. A timer query's times are the timing model's (gpu::Gpu).
struct QueryRecord {
    uint64_t number = 0;  // the n-th query begun (or counter) in the run
    uint32_t id = 0, target = 0;
    uint64_t begin_call = 0, end_call = 0;  // a TIMESTAMP counter: its call, twice
    uint64_t count = 0;  // samples passed or primitives generated; unused by timer queries
    // False when a draw it brackets was not run (a frame timing-only
    // sampling left unrendered): `count` is then not the draws' count.
    bool counted = true;
};

// The program reading a query's result (glGetQueryObject*), and what the
// capture's own GL answered.
struct QueryReadback {
    uint64_t call_no = 0;
    uint32_t id = 0;
    uint64_t captured = 0;
    int64_t query = -1;  // the QueryRecord number it reads (-1: none ended with that id)
};

struct FrameRecord {
    uint32_t index = 0;
    uint64_t present_call = 0;
    uint32_t width = 0, height = 0;
    size_t first_draw = 0, num_draws = 0;
    size_t first_query = 0, num_queries = 0;  // the queries that ended in it
    std::vector<QueryReadback> readbacks;
    Counters totals;       // draws and clears of the frame
    bool rendered = true;  // false: its GPU work was skipped (set_render_plan)
};

// Receives each presented frame.
class FrameSink {
  public:
    virtual ~FrameSink() = default;
    // Whether frame `index` is read back when presented; if not, the frame
    // goes to not_read() (reading a 1080p frame back costs as much as a
    // clear, and `--frames none` wants none).
    virtual bool wants(uint32_t index) const { return true; }
    virtual void frame(uint32_t index, Image img) = 0;
    // A SNAPSHOT packet's image (`gpusim run --snapshot`), after call `call_no`.
    virtual void snapshot(uint64_t call_no, Image img) {}
    // A frame presented and not read back: not wanted, or presented without
    // its GPU work (FunctionalGpu::set_render_plan).
    virtual void not_read(uint32_t index) {}
};

// Compiled programs, shared by every GPU instance in the process: a program
// is compiled once however many times it is defined.
class ProgramCache {
  public:
    static const shader::NativeProgram& get(const gcs::ProgramPkt& p);
};

class FunctionalGpu;

// A batch of vertices to shade together: (index, vertex id) per lane.
struct VertexBatch {
    uint32_t instance = 0;
    std::vector<std::pair<uint32_t, uint32_t>> lanes;
    uint32_t max_id = 0;
};

// A geometry shader's input primitive: its vertices (ids of the stage
// before, in the order the shader sees them), gl_PrimitiveIDIn and the
// instance.
struct GeomPrim {
    uint32_t v[6];
    uint32_t primitive_id = 0, instance = 0;
};
// Splits vertex references into geometry shader input primitives of `mode`
// (adjacency modes included), numbering them from `primitive_id` on.
void assemble_geometry_input(uint32_t mode, const uint32_t* refs, uint32_t n,
                             uint32_t& primitive_id, uint32_t instance, std::vector<GeomPrim>& out);
// Fails, naming the call, when the draw's primitives are not the input the
// geometry shader declares (GL 4.6 §11.3.1).
void check_geometry_input(const isa::Program& gs, uint32_t mode, bool tessellated,
                          const isa::Program* tes, uint64_t call_no);

// Up to warp_width / 4 quads shaded together, and their results.
struct FragmentWarp {
    uint64_t sequence = 0;  // order of the quads, for the ROP
    std::vector<Quad> quads;
    // What shading reads of its quads' primitives, taken from the draw by
    // DrawRun::capture_primitives: once taken, shading the warp reads
    // nothing that rasterizing later primitives changes (their list and the
    // vertex store grow), so it may run on another host thread meanwhile.
    struct Primitives {
        bool captured = false;
        struct Info {
            bool front = false, is_point = false;
            uint32_t primitive_id = 0;
            float px = 0, py = 0, psize = 1;
            float dzdx = 0, dzdy = 0;  // window z slope: depth at a sample
            uint32_t layer = 0;        // of a layered framebuffer (the ROP's)
        };
        std::vector<Info> info;         // each primitive (consecutive quads' shared)
        std::vector<Plane> planes;      // per primitive: 1/w, then two per interpolated slot
        std::vector<float> provoking;   // per primitive: its provoking vertex's slots
        std::vector<uint32_t> of_quad;  // per quad: its primitive's index in `info`
    } prims;
    std::vector<std::array<RGBA, 4>> color;  // fragment output 0
    // Fragment outputs 1 .. 3, for the colour targets bound to them (MRT).
    std::array<std::vector<std::array<RGBA, 4>>, gcs::kMaxColorTargets - 1> more_color;
    std::vector<std::array<float, 4>> depth;
    std::vector<uint32_t> sample_mask;  // per lane: gl_SampleMask, when written (else empty)
    uint64_t killed = 0;
    bool shaded = false;
};

// What one host thread shades a draw's vertex batches and fragment warps
// with: its warps and texture unit, and where the counters of
// what it shades go. Worker 0's are the draw's own; another worker's texture
// unit and counters are its own, added to the draw's when the draw ends.
struct ShadeContext {
    TextureUnit* tex = nullptr;
    Counters* counters = nullptr;
    isa::Warp vwarp, fwarp;
    std::unique_ptr<TextureUnit> own_tex;
    std::unique_ptr<Rop> own_rop;  // the draw's ROP state, counters its own
    Counters own_counters;
};

// One draw, executed stage by stage. The functional GPU runs the stages one
// after the other; the SystemC GPU runs each in the module of its block.
// Vertex batches may be shaded in any order, and so may fragment warps;
// primitives, the early tests and the ROP work in order.
class DrawRun {
  public:
    DrawRun(FunctionalGpu& gpu, const gcs::DrawPkt& d);
    ~DrawRun();

    // Vertex fetch and the post-transform cache have made these batches.
    const std::vector<VertexBatch>& vertex_batches() const { return batches_; }
    // `worker` names the ShadeContext: batches (and fragment warps) may be
    // shaded on different workers at once, once prepare_workers(n) has made
    // contexts for workers 0 .. n-1.
    void shade_vertices(size_t batch, isa::WarpTrace* trace, uint32_t worker = 0);
    // `rop`: with ROP state of their own, for rop_tiles (the functional
    // level; the timing model's ROP runs on the simulation thread).
    void prepare_workers(uint32_t n, bool rop = true);
    // Attributes fetched from memory for a batch (for the vertex fetch's
    // traffic), and the index bytes the draw reads.
    void attribute_addresses(size_t batch, std::vector<std::pair<uint64_t, uint32_t>>& out) const;
    uint64_t index_bytes() const { return uint64_t(pkt_.count) * pkt_.index_size; }
    uint64_t index_address() const { return pkt_.index_address; }

    // Primitives in order; each needs vertex ids up to primitive_needs().
    size_t num_primitives() const { return prims_in_.size(); }
    uint32_t primitive_needs(size_t k) const;
    // Clips, culls and rasterizes primitive k, then runs hierarchical Z and
    // the early tests on its quads. Returns the quads it added.
    size_t primitive(size_t k);
    void stipple(std::vector<Quad>& quads, size_t first) const;
    void line_stipple(std::vector<Quad>& quads, size_t first, const WindowVertex& a,
                      const WindowVertex& b);
    // The next warp of ready quads: full warps only unless `flush`. At most
    // `quads_allowed` quads in total are handed out (the timing model lets
    // primitive assembly run ahead of the rasterizer's clock).
    bool next_fragment_warp(FragmentWarp& w, bool flush, size_t quads_allowed = SIZE_MAX);
    // Quads that passed the early tests so far, and those handed out.
    size_t quads_ready_total() const { return quads_total_; }
    size_t quads_taken() const { return quads_taken_; }
    // Cumulative functional statistics of the GPU's units (the timing model
    // takes differences around each primitive).
    const RasterStats& raster_stats() const;
    const RopCounters& rop_counters() const;
    const ClipStats& clip_stats() const;
    void shade_fragments(FragmentWarp& w, isa::WarpTrace* trace, uint32_t worker = 0);
    // Takes what shading `w` needs of its primitives (shade_fragments does
    // it if not yet done). Not thread-safe with primitive().
    void capture_primitives(FragmentWarp& w) const;
    // Shading reads what the draw writes (a feedback loop): its warps must
    // shade when the ROP has written the warps before them, not ahead.
    bool feedback() const { return feedback_; }

    // Tessellation (a GL_PATCHES draw). The vertex shader's batches come
    // first; then control warps, each of whole patches (one lane per output
    // vertex); the tessellator, patch by patch in order; and evaluation
    // batches of domain points. The primitives above are the tessellator's,
    // growing as patches are tessellated.
    bool tessellated() const { return tes_ != nullptr; }
    // Without one (desktop GL), "control warps" are groups of input patches
    // the tessellator takes as they are (shade_control copies them).
    bool has_control_shader() const { return tcs_ != nullptr; }
    size_t num_patches() const { return patches_.size(); }
    size_t num_control_warps() const { return control_warps_; }
    size_t control_warp_of(size_t patch) const { return patch / patches_per_warp_; }
    size_t patches_per_warp() const { return patches_per_warp_; }
    // The largest vertex shader id the patches of control warp w read.
    uint32_t control_warp_needs(size_t w) const;
    void shade_control(size_t w, isa::WarpTrace* trace);
    // Runs the primitive generator on patch p (its control warp must have
    // run); returns what it made. Domain points fill evaluation batches.
    struct TessWork {
        uint32_t points = 0, primitives = 0;
        bool discarded = false;
        size_t batches_closed = 0;  // evaluation batches this patch completed
    };
    TessWork tessellate(size_t patch);
    // After the last patch: closes the partly filled evaluation batch;
    // returns whether there was one.
    bool close_domain_batch();
    const std::vector<VertexBatch>& domain_batches() const { return domain_batches_; }
    void shade_evaluation(size_t batch, isa::WarpTrace* trace);
    // Geometry shading. Its input primitives are the draw's (or, when
    // tessellated, the tessellator's, growing as patches are tessellated);
    // each geometry warp takes whole primitives, one lane per invocation.
    // A warp's emitted primitives join the primitives above when it is
    // released, warp by warp in order.
    bool has_geometry() const { return gs_ != nullptr; }
    size_t num_geometry_inputs() const { return geom_in_.size(); }
    size_t geometry_prims_per_warp() const { return geom_prims_per_warp_; }
    // Warps whose primitives are all known (tessellation: so far).
    size_t num_geometry_warps() const;
    // The largest id of the stage before that geometry warp w reads.
    uint32_t geometry_warp_needs(size_t w) const;
    void shade_geometry(size_t w, isa::WarpTrace* trace);
    void release_geometry(size_t w);
    size_t geometry_released() const { return geom_released_; }
    const isa::Program& geometry_program() const { return *gs_; }
    const isa::Program& control_program() const { return *tcs_; }
    const isa::Program& evaluation_program() const { return *tes_; }
    // Depth/stencil (when late), blending and colour writes: in sequence order.
    void rop(const FragmentWarp& w);
    // The same for the pixels of part `part` of `parts` of the screen (8x8
    // tiles of sample slots, the hierarchical Z's, dealt out in turn), with
    // ShadeContext `part`'s ROP and counters: the parts of a warp may run at
    // once, each taking the warps in order, so every pixel sees the order of
    // rop(). Records no last_rop_pixels().
    void rop_tiles(const FragmentWarp& w, uint32_t part, uint32_t parts);
    // The ROP work of a draw that may run on a host thread ahead of the
    // timing model's ROP: its depth and stencil tests, if any, ran early and
    // its shading does not read its target, so its ROP only blends and
    // writes colour, which nothing reads but later warps' ROP (in order) and
    // packets ordered after the draw. rop_ahead() is rop() for such a draw's
    // warps (primitives captured), with ROP state and counters of its own
    // (added to the draw's at finish()): called on them in sequence order by
    // one thread at a time, once prepare_rop_ahead() has run on this one. It
    // records the pixels written, as last_rop_pixels(), into `pixels`.
    bool rop_ahead_allowed() const { return !late_tests() && !feedback_; }
    // rop_tiles() for such a draw while primitive() runs on another thread:
    // part p's ROP state and counters are its own (part 0's too, not the
    // draw's, which the rasterizer's early tests use), added to the draw's
    // at finish(). The warp's primitives must be captured. Once
    // prepare_rop_parts(parts) has run, the parts may run at once, each
    // taking the warps in order.
    void prepare_rop_parts(uint32_t parts);
    void rop_part(const FragmentWarp& w, uint32_t part, uint32_t parts);
    void prepare_rop_ahead();
    void rop_ahead(const FragmentWarp& w, std::vector<std::array<int32_t, 4>>& pixels);
    // Per-pixel work the ROP did for a warp: depth tests and colour writes,
    // for its caches: (x, y, blended | layer << 1, colour target) of every
    // write, x and y the sample's slot in the surface (the pixel when
    // single-sampled), layer the layered framebuffer's (0 when not layered).
    const std::vector<std::array<int32_t, 4>>& last_rop_pixels() const { return rop_pixels_; }
    // Colour target t's surface (0: RENDER_TARGETS' colour; 1 .. 3 MRT).
    const gcs::SurfaceDesc& color_target(uint32_t t) const;
    // Early-test positions (sample slots) of the last primitive (for the
    // depth cache), and the layer they are in.
    uint32_t last_layer() const { return rop_.layer(); }
    uint32_t primitive_layer(uint32_t prim) const { return prims_[prim].layer; }
    const std::vector<std::pair<int32_t, int32_t>>& last_early_tests() const {
        return early_pixels_;
    }

    // Ends the draw: fills the record and hands it to the GPU.
    void finish();

    const isa::Program& vertex_program() const { return *vs_; }
    const isa::Program& fragment_program() const { return *fs_; }
    bool early_z() const { return early_z_; }
    // Depth or stencil tests can fail fragments; and they run in the ROP,
    // after shading (not early).
    bool tests_enabled() const { return tests_; }
    bool late_tests() const { return tests_ && !early_z_; }
    uint32_t warp_width() const;
    Counters& counters() { return rec_.counters; }
    const gcs::RenderTargetsPkt& targets() const { return targets_; }
    // The memory the draw may read (index, vertex, uniform and texture
    // data) and write (its render targets), for the ordering of draws in
    // flight together with each other and with the packets after them.
    const MemoryRanges& reads() const { return reads_; }
    const MemoryRanges& writes() const { return writes_; }

  private:
    void fetch_attribute(uint32_t attrib, uint32_t index, uint32_t instance, uint32_t out[4],
                         bool integer, Counters& c);
    // A geometry stage's outputs of `lanes` into the vertex store.
    void store_outputs(const isa::Program& p, const isa::Warp& w,
                       const std::vector<std::pair<uint32_t, uint32_t>>& lanes);
    // A stage's outputs of `lanes` as rows of patch memory (the next
    // stage reads them there: control or geometry shaders).
    void store_rows(const isa::Program& p, const isa::Warp& w,
                    const std::vector<std::pair<uint32_t, uint32_t>>& lanes,
                    std::vector<uint32_t>& rows);
    void setup_geometry();
    void note_memory(const std::vector<uint32_t>& indices, uint32_t restart);
    // Control "warp" w's patches when there is no control shader.
    void pass_patches(size_t w);
    // fn(address, bytes, stride, divisor) of each vertex array the vertex
    // shader reads (enabled attributes at its input locations).
    template <typename Fn>
    void for_each_array(const gcs::RegisterFile& regs, Fn&& fn) const;
    // A point's size: the last geometry stage's gl_PointSize, or 1.
    float point_size(uint32_t vertex);
    void load_uniforms(isa::Warp& w) const;
    void begin_warp(isa::Warp& w, size_t lanes, bool quads, isa::WarpTrace* trace,
                    TextureUnit& tex);
    // `record`: where the pixels written go (or nowhere); `captured`: the
    // quads' layers from the warp's captured primitives, not the draw's list
    // (which the rasterizer grows meanwhile).
    void rop_on(const FragmentWarp& w, Rop& rop, Counters& c, uint32_t part, uint32_t parts,
                std::vector<std::array<int32_t, 4>>* record, bool captured);

    FunctionalGpu& g_;
    gcs::DrawPkt pkt_;
    DrawRecord rec_;
    // The draw's own state, taken when it starts: draws in flight together
    // each keep theirs while later packets change the GPU's.
    gcs::RegisterFile regs_;
    gcs::RenderTargetsPkt targets_;
    gcs::MoreColorTargetsPkt more_targets_;
    TextureUnit tex_;
    Rop rop_;
    Clipper clipper_;
    Rasterizer raster_;
    VertexStore vstore_;
    std::vector<RasterPrim> prims_;
    // The input slots the fragment shader interpolates (its IPA, IPAO and
    // IPAS), and each slot's index among them.
    std::vector<uint32_t> ipa_slots_;
    std::vector<int32_t> slot_index_;
    MemoryRanges reads_, writes_;
    bool feedback_ = false;
    const isa::Program* vs_ = nullptr;
    const isa::Program* fs_ = nullptr;
    const isa::Program* tcs_ = nullptr;
    const isa::Program* tes_ = nullptr;
    const isa::Program* gs_ = nullptr;
    const isa::Program* last_geometry_ = nullptr;  // whose outputs are rasterized: gs_, tes_ or vs_
    // Geometry state: input primitives, the evaluation shader's outputs
    // (rows, when tessellated), each warp's emitted primitives until released.
    std::vector<GeomPrim> geom_in_;
    std::vector<uint32_t> tes_rows_;
    uint32_t tes_count_ = 0;
    size_t geom_prims_per_warp_ = 1, geom_released_ = 0;
    std::vector<std::vector<Primitive>> geom_prims_;
    std::vector<isa::GeometryOut> geom_out_;
    std::vector<uint32_t> geom_in_mem_;
    isa::Warp gwarp_;
    // Tessellation state.
    struct Patch {
        uint32_t first = 0;  // into patch_refs_
        uint32_t primitive_id = 0;
        uint32_t max_id = 0;  // largest vertex shader id it reads
    };
    uint32_t patch_vertices_ = 0, patches_per_warp_ = 1;
    size_t control_warps_ = 0;
    std::vector<Patch> patches_;
    std::vector<uint32_t> patch_refs_;  // vertex shader ids, patch_vertices_ per patch
    std::vector<uint32_t> vs_out_;      // per vertex shader id: isa::kPatchVertexDwords dwords
    uint32_t vs_count_ = 0;
    std::vector<std::vector<uint32_t>> patch_out_;  // per patch: its control shader's output patch
    std::vector<uint32_t> control_in_;
    std::vector<VertexBatch> domain_batches_;  // lanes: (patch, vertex store id)
    VertexBatch open_domain_;
    std::vector<TessCoord> domain_coord_;  // by vertex store id (domain points only)
    TessParams tess_;
    // The default levels, for patches no control shader writes.
    std::array<float, 4> default_outer_{};
    std::array<float, 2> default_inner_{};
    isa::Warp cwarp_, ewarp_;
    Viewport vp_;
    // The viewport array (GL 4.6 §13.6.1) and each viewport's rasterizer
    // bounds, when the last vertex stage writes gl_ViewportIndex (else only
    // viewport 0, in vp_); the viewport vp_ and the bounds now hold.
    std::vector<Viewport> viewports_;
    std::vector<Rect> viewport_bounds_;
    uint32_t viewport_ = 0;
    // The layers of a layered framebuffer that gl_Layer may pick (GL 4.6
    // §9.8): the most of any target's, when the last vertex stage writes
    // it; 0 otherwise (every primitive draws into layer 0).
    uint32_t layers_ = 0;
    // Each primitive's layer and viewport, from its provoking vertex, as
    // llvmpipe takes them (lp_setup_tri.c): a layer past the last is the
    // last, a viewport index outside the array is viewport 0.
    void select_layer_and_viewport(const Primitive& p, uint32_t& layer);
    // Samples per pixel of the render targets, and their slots' grid.
    uint32_t samples_ = 1;
    // Per-sample shading (GL 4.6 §14.3.1.1): each quad past the early tests
    // becomes one per covered sample, shaded at that sample.
    bool per_sample_ = false;
    std::vector<Quad> sample_quads_;
    gcs::SampleGrid grid_;
    // Window depth at sample s of pixel p of a quad (the primitive's depth
    // plane at the sample's position).
    float sample_z(const Quad& q, uint32_t p, uint32_t s) const;
    bool early_z_ = false, ccw_front_ = true, discard_all_ = false, tests_ = false;
    uint32_t cull_ = 0;
    uint32_t polygon_mode_ = 0;  // 0 (fill), GL_LINE or GL_POINT
    uint32_t draw_mode_ = 0;     // the draw's primitive mode
    uint32_t line_stipple_ = 0;  // REG_LINE_STIPPLE
    float stipple_counter_ = 0;  // GL 2.1 §3.4.2's s at the next line's start
    bool stipple_ = false;       // REG_POLYGON_STIPPLE, and its rows
    std::array<uint32_t, 32> stipple_rows_{};
    uint32_t poly_offset_ = 0;  // REG_POLY_OFFSET_ENABLE: bit 0 fill, 1 line, 2 point mode
    float line_width_ = 1, po_factor_ = 0, po_units_ = 0, depth_r_ = 0;
    std::vector<VertexBatch> batches_;
    std::vector<Primitive> prims_in_;
    std::vector<std::array<WindowVertex, 3>> tris_;
    std::vector<uint8_t> tri_edges_;       // each of tris_' boundary edges (Clipper::triangle)
    const uint8_t* edge_flags_ = nullptr;  // EDGE_FLAGS_ADDR: a byte per triangle
    uint32_t edge_flag_count_ = 0;
    std::vector<Quad> ready_;  // quads past the early tests, not yet in a warp
    size_t ready_at_ = 0;
    size_t quads_total_ = 0, quads_taken_ = 0;
    uint64_t next_sequence_ = 0;
    std::vector<std::unique_ptr<ShadeContext>> contexts_;  // by worker
    // A copy of the draw's ROP state for colour writes only, with counters
    // of its own and the hierarchical Z detached (rop_ahead, rop_part).
    std::unique_ptr<Rop> colour_rop() const;
    std::unique_ptr<Rop> ahead_rop_;               // rop_ahead()'s
    std::vector<std::unique_ptr<Rop>> part_rops_;  // rop_part()'s
    std::vector<Counters> part_counters_;
    Counters ahead_counters_;
    std::vector<std::array<int32_t, 4>> rop_pixels_;
    std::vector<std::pair<int32_t, int32_t>> early_pixels_;
};

class FunctionalGpu : public gcs::PacketSink {
  public:
    explicit FunctionalGpu(const PipelineConfig& cfg, FrameSink* frames = nullptr);
    ~FunctionalGpu() override;

    void packet(gcs::Packet&& p) override;
    // Packets other than draws (the SystemC GPU runs draws through DrawRun).
    void execute(const gcs::Packet& p);

    // Every draw so far, by number; a streamed report releases those of the
    // frames it has written (release_draws_before).
    const RecordLog<DrawRecord>& draws() const { return draws_; }
    void release_draws_before(size_t n) { draws_.release_before(n); }
    // The queries ended so far, in order; let go with their frame's draws.
    const RecordLog<QueryRecord>& queries() const { return queries_; }
    void release_queries_before(size_t n) { queries_.release_before(n); }
    // The number QueryPkt BEGIN or COUNTER gave the last query it started.
    uint64_t last_query_number() const { return next_query_ - 1; }
    // Told each frame's number after its present (and the frame sink).
    std::function<void(uint32_t)> on_frame;
    const std::vector<FrameRecord>& frames() const { return frames_; }
    const Counters& totals() const { return totals_; }
    GpuMemory& memory() { return mem_; }
    const gcs::RegisterFile& registers() const { return regs_; }
    const PipelineConfig& config() const { return cfg_; }
    TextureUnit& texture_unit() { return tex_; }
    const gcs::RenderTargetsPkt& render_targets() const { return targets_; }
    const gcs::MoreColorTargetsPkt& more_color_targets() const { return more_targets_; }

    // The early-Z decision, in one place: depth and stencil are tested
    // before shading when the fragment shader cannot change their outcome
    // (it neither discards nor writes depth) and alpha-to-coverage is off.
    static bool use_early_z(const isa::Program& fs, const gcs::RegisterFile& regs);

    // Timing-only frame sampling: per frame, whether its GPU work runs.
    // In a frame marked false, draws are recorded but not run, and clears,
    // copies and mipmap builds are skipped; uploads, state and programs
    // still apply, and the present records the frame without an image.
    // Frames past the plan's end render.
    void set_render_plan(std::vector<bool> render) { render_ = std::move(render); }
    bool rendering() const { return frame_index_ >= render_.size() || render_[frame_index_]; }

  private:
    friend class DrawRun;
    void draw(const gcs::DrawPkt& d);
    void clear(const gcs::ClearPkt& c);
    void present(const gcs::PresentPkt& p);
    void account_shader(const isa::ExecStats& s, bool vertex, Counters& c);
    void record(DrawRecord&& r);
    void query(const gcs::QueryPkt& q);

    PipelineConfig cfg_;
    FrameSink* frame_sink_;
    GpuMemory mem_;
    gcs::RegisterFile regs_ = gcs::default_registers();
    std::map<uint32_t, const shader::NativeProgram*> programs_;
    gcs::RenderTargetsPkt targets_;
    gcs::MoreColorTargetsPkt more_targets_;
    TextureUnit tex_;
    HiZStore hiz_;
    Rop rop_;                               // clears
    std::unique_ptr<WorkerPool> workers_;   // with more than one thread
    std::vector<FragmentWarp> warps_;       // a draw's warps shaded together
    std::vector<FragmentWarp> warps_next_;  // the next round's, while warps_ shade
    // Vertex stores and primitive lists of finished draws, kept for the next
    // ones (their capacity is what a draw's vertices grew them to).
    std::vector<VertexStore> spare_stores_;
    std::vector<std::vector<RasterPrim>> spare_prims_;
    // Quad lists and early-test positions likewise (a large triangle's
    // quads would otherwise grow and page in a fresh list each draw).
    std::vector<std::vector<Quad>> spare_quads_;
    std::vector<std::vector<std::pair<int32_t, int32_t>>> spare_pixels_;
    template <typename T>
    static T take_spare(std::vector<T>& spare) {
        if (spare.empty()) return T();
        T t = std::move(spare.back());
        spare.pop_back();
        return t;
    }

    RecordLog<DrawRecord> draws_;
    std::vector<FrameRecord> frames_;
    // Queries: those begun and not ended, by target; those ended; the next
    // number; the number of the last ended query of each id; this frame's
    // first ended query and readbacks.
    std::map<uint32_t, QueryRecord> open_queries_;
    RecordLog<QueryRecord> queries_;
    uint64_t next_query_ = 0;
    std::map<uint32_t, uint64_t> last_query_of_id_;
    size_t frame_first_query_ = 0;
    std::vector<QueryReadback> frame_readbacks_;
    Counters frame_counters_, totals_;
    size_t frame_first_draw_ = 0;
    uint32_t frame_index_ = 0;
    std::vector<bool> render_;  // set_render_plan
};

}  // namespace gpusim::func
