#include "gpu/policy/clustering.hpp"

#include <cctype>

#include <algorithm>
#include <cmath>
#include <limits>

#include "gcs/registers.hpp"
#include "shader/frontend.hpp"

namespace gpusim::gpu {

namespace {
enum : size_t { Draws, Vertices, Primitives, Clears, Uploads, Programs, Targets, Instances };

bool ident(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
}

// A GLSL sampler type (sampler2D, samplerCube, isampler3D, ...) as a whole
// token outside comments.
bool declares_sampler(const std::string& src) {
    for (size_t i = 0; i < src.size();) {
        if (src.compare(i, 2, "//") == 0) {
            i = src.find('\n', i);
            if (i == std::string::npos) return false;
        } else if (src.compare(i, 2, "/*") == 0) {
            i = src.find("*/", i + 2);
            if (i == std::string::npos) return false;
            i += 2;
        } else if (ident(src[i])) {
            size_t j = i;
            while (j < src.size() && ident(src[j])) ++j;
            size_t k = i + (src[i] == 'i' || src[i] == 'u' ? 1 : 0);
            if (src.compare(k, 7, "sampler") == 0 && j > k + 7 &&
                (std::isupper(static_cast<unsigned char>(src[k + 7])) ||
                 std::isdigit(static_cast<unsigned char>(src[k + 7]))))
                return true;
            i = j;
        } else {
            ++i;
        }
    }
    return false;
}

uint64_t primitives(uint32_t mode, uint64_t n) {
    switch (mode) {
        case 0:
            return n;  // points
        case 1:
            return n / 2;  // lines
        case 2:
            return n;  // line loop
        case 3:
            return n ? n - 1 : 0;  // line strip
        case 4:
            return n / 3;  // triangles
        case 5:
        case 6:
            return n >= 3 ? n - 2 : 0;  // strip, fan
        default:
            return n;
    }
}
}  // namespace

const char* FrameFeatures::name(size_t i) {
    static const char* n[kCount] = {"draws",
                                    "vertices",
                                    "primitives",
                                    "clears",
                                    "upload_bytes",
                                    "program_changes",
                                    "render_target_changes",
                                    "instances"};
    return n[i];
}

void FrameFeatures::observe(const gcs::Packet& p) {
    std::visit(
        [&](const auto& x) {
            using T = std::decay_t<decltype(x)>;
            if constexpr (std::is_same_v<T, gcs::DrawPkt>) {
                cur_[Draws] += 1;
                draws_patches_ |= x.mode == 0x000E;  // GL_PATCHES
                cur_[Vertices] += double(x.count) * x.instances;
                cur_[Primitives] += double(primitives(x.mode, x.count)) * x.instances;
                cur_[Instances] += x.instances;
                if (program_ != last_program_) cur_[Programs] += 1;
                last_program_ = program_;
            } else if constexpr (std::is_same_v<T, gcs::SetRegsPkt>) {
                for (size_t i = 0; i < x.values.size(); ++i)
                    if (x.first + i == gcs::REG_PROGRAM) program_ = x.values[i];
            } else if constexpr (std::is_same_v<T, gcs::TexturePkt>) {
                if (size_t(x.desc.format) < texture_formats_.size())
                    texture_formats_[size_t(x.desc.format)] = true;
            } else if constexpr (std::is_same_v<T, gcs::ClearPkt>) {
                cur_[Clears] += 1;
            } else if constexpr (std::is_same_v<T, gcs::ProgramPkt>) {
                for (const auto& sh : x.shaders) {
                    samples_textures_ |= declares_sampler(sh.source);
                    uses_geometry_ |= sh.stage == uint8_t(shader::Stage::Geometry);
                }
            } else if constexpr (std::is_same_v<T, gcs::WriteMemPkt> ||
                                 std::is_same_v<T, gcs::WriteSurfacePkt>) {
                cur_[Uploads] += double(x.data.size());
            } else if constexpr (std::is_same_v<T, gcs::RenderTargetsPkt>) {
                cur_[Targets] += 1;
            } else if constexpr (std::is_same_v<T, gcs::PresentPkt>) {
                frames_.push_back(cur_);
                std::fill(cur_.begin(), cur_.end(), 0.0);
            }
        },
        p);
}

FrameClusters cluster_frames(const std::vector<std::vector<double>>& features, size_t k) {
    const size_t n = features.size();
    FrameClusters out;
    out.representative.assign(n, -1);
    if (n == 0) return out;
    k = std::clamp<size_t>(k, 1, n);
    if (k == n) {
        // Every frame simulated: each is its own representative.
        for (size_t i = 0; i < n; ++i) {
            out.representative[i] = int64_t(i);
            out.representatives.push_back(i);
        }
        return out;
    }
    const size_t d = features[0].size();
    // log scale, then zero mean and unit variance per measure
    std::vector<std::vector<double>> x(n, std::vector<double>(d));
    for (size_t j = 0; j < d; ++j) {
        double mean = 0, var = 0;
        for (size_t i = 0; i < n; ++i) mean += x[i][j] = std::log1p(features[i][j]);
        mean /= double(n);
        for (size_t i = 0; i < n; ++i) var += (x[i][j] - mean) * (x[i][j] - mean);
        const double sd = std::sqrt(var / double(n));
        for (size_t i = 0; i < n; ++i) x[i][j] = sd > 0 ? (x[i][j] - mean) / sd : 0.0;
    }
    auto dist = [&](const std::vector<double>& a, const std::vector<double>& b) {
        double s = 0;
        for (size_t j = 0; j < d; ++j) s += (a[j] - b[j]) * (a[j] - b[j]);
        return s;
    };
    std::vector<std::vector<double>> c{x[0]};
    while (c.size() < k) {
        size_t far = 0;
        double best = -1;
        for (size_t i = 0; i < n; ++i) {
            double m = std::numeric_limits<double>::max();
            for (const auto& cc : c) m = std::min(m, dist(x[i], cc));
            if (m > best) best = m, far = i;
        }
        if (best <= 0) break;  // fewer distinct frames than k
        c.push_back(x[far]);
    }
    k = c.size();
    std::vector<size_t> assign(n, 0);
    for (int iter = 0; iter < 100; ++iter) {
        bool changed = false;
        for (size_t i = 0; i < n; ++i) {
            size_t b = 0;
            for (size_t q = 1; q < k; ++q)
                if (dist(x[i], c[q]) < dist(x[i], c[b])) b = q;
            changed |= b != assign[i];
            assign[i] = b;
        }
        for (size_t q = 0; q < k; ++q) {
            std::vector<double> s(d, 0.0);
            size_t m = 0;
            for (size_t i = 0; i < n; ++i)
                if (assign[i] == q) {
                    for (size_t j = 0; j < d; ++j) s[j] += x[i][j];
                    ++m;
                }
            if (m)
                for (size_t j = 0; j < d; ++j) c[q][j] = s[j] / double(m);
        }
        if (!changed && iter) break;
    }
    // Each cluster's representative: the member nearest its centre; among
    // members equally near, the middle one in frame order (so that a run of
    // identical frames is represented by a warmed-up frame, not its first).
    double err_num = 0, err_den = 0;
    for (size_t q = 0; q < k; ++q) {
        double best = std::numeric_limits<double>::max();
        std::vector<size_t> nearest;
        for (size_t i = 0; i < n; ++i) {
            if (assign[i] != q) continue;
            const double dd = dist(x[i], c[q]);
            if (dd < best - 1e-12) {
                best = dd;
                nearest.clear();
            }
            if (dd <= best + 1e-12) nearest.push_back(i);
        }
        if (nearest.empty()) continue;
        const int64_t rep = int64_t(nearest[nearest.size() / 2]);
        out.representatives.push_back(size_t(rep));
        for (size_t i = 0; i < n; ++i) {
            if (assign[i] != q) continue;
            out.representative[i] = rep;
            // The spread of the raw measures around the representative's.
            for (size_t j = 0; j < d; ++j) {
                err_num += std::fabs(features[i][j] - features[size_t(rep)][j]);
                err_den += features[i][j];
            }
        }
    }
    std::sort(out.representatives.begin(), out.representatives.end());
    out.estimated_error = err_den > 0 ? err_num / err_den : 0.0;
    return out;
}

double draw_work(uint64_t vs_lane_instructions, uint64_t ps_lane_instructions, uint64_t texels,
                 uint64_t pixels_written, uint64_t rs_quads) {
    return double(vs_lane_instructions + ps_lane_instructions) + 4.0 * double(texels) +
           4.0 * double(pixels_written) + 4.0 * double(rs_quads) + 1.0;
}

}  // namespace gpusim::gpu
