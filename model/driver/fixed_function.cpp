#include "driver/fixed_function.hpp"

#include <fmt/format.h>

namespace gpusim::driver {

namespace {

constexpr uint32_t kAmbient = 0x1200, kDiffuse = 0x1201, kSpecular = 0x1202, kEmission = 0x1600,
                   kAmbientAndDiffuse = 0x1602;
constexpr uint32_t kFront = 0x0404, kBack = 0x0405, kFrontAndBack = 0x0408;
constexpr uint32_t kLinear = 0x2601, kExp = 0x0800, kExp2 = 0x0801;
constexpr uint32_t kObjectLinear = 0x2401, kEyeLinear = 0x2400, kSphereMap = 0x2402,
                   kNormalMap = 0x8511, kReflectionMap = 0x8512;
constexpr uint32_t kTex1D = 0x0DE0, kTex2D = 0x0DE1, kTex3D = 0x806F, kTexCube = 0x8513,
                   kTexRect = 0x84F5;
constexpr uint32_t kReplace = 0x1E01, kModulate = 0x2100, kDecal = 0x2101, kBlend = 0x0BE2,
                   kAdd = 0x0104, kCombine = 0x8570, kAddSigned = 0x8574, kInterpolate = 0x8575,
                   kSubtract = 0x84E7, kDot3Rgb = 0x86AE, kDot3Rgba = 0x86AF;
constexpr uint32_t kConstant = 0x8576, kPrimaryColor = 0x8577, kPrevious = 0x8578,
                   kTextureSrc = 0x1702;
constexpr uint32_t kRgba = 0x1908, kRgb = 0x1907, kAlpha = 0x1906, kLuminance = 0x1909,
                   kLuminanceAlpha = 0x190A, kIntensity = 0x8049;

bool any_texgen(const FfKey& k, uint32_t unit, uint32_t mode) {
    for (uint32_t m : k.texgen[unit])
        if (m == mode) return true;
    return false;
}

bool needs_normal(const FfKey& k) {
    if (k.lighting) return true;
    for (uint32_t u = 0; u < shader::kCompatTextureCoords; ++u)
        if (any_texgen(k, u, kSphereMap) || any_texgen(k, u, kNormalMap) ||
            any_texgen(k, u, kReflectionMap))
            return true;
    return false;
}

// The material property `what` of a face: gl_Color where GL_COLOR_MATERIAL
// tracks it (GL 2.1 §2.14.3), the material otherwise.
std::string material(const FfKey& k, bool back, const char* what, uint32_t prop) {
    const uint32_t face = k.color_material_face;
    const bool face_tracks = face == kFrontAndBack || face == (back ? kBack : kFront);
    const bool tracks = k.color_material && face_tracks &&
                        (k.color_material == prop || (k.color_material == kAmbientAndDiffuse &&
                                                      (prop == kAmbient || prop == kDiffuse)));
    if (tracks) return "gl_Color";
    return fmt::format("gl_{}Material.{}", back ? "Back" : "Front", what);
}

// GL 2.1 §2.14.1's lighting equation for one face: the primary colour into
// `prim`, the specular sum into `spec` (added to the primary unless the
// specular colour is separate).
std::string lighting(const FfKey& k, bool back) {
    std::string s;
    const std::string n = back ? "-n" : "n";
    const std::string side = back ? "b" : "f";
    s += fmt::format("  vec3 {0}_sum = ({1}).rgb + ({2}).rgb * gl_LightModel.ambient.rgb;\n", side,
                     material(k, back, "emission", kEmission),
                     material(k, back, "ambient", kAmbient));
    s += fmt::format("  vec3 {}_spec = vec3(0.0);\n", side);
    const std::string shininess = fmt::format("gl_{}Material.shininess", back ? "Back" : "Front");
    for (uint32_t i = 0; i < shader::kCompatLights; ++i) {
        if (!(k.lights & (1u << i))) continue;
        const std::string L = fmt::format("gl_LightSource[{}]", i);
        s += "  {\n";
        s += "    vec3 L; float att = 1.0;\n";
        if (k.local_lights & (1u << i)) {
            s += fmt::format("    vec3 d = {0}.position.xyz / {0}.position.w - ecPos;\n", L);
            s += "    float dist = length(d);\n    L = d / dist;\n";
            s += fmt::format(
                "    att = 1.0 / ({0}.constantAttenuation + {0}.linearAttenuation * dist + "
                "{0}.quadraticAttenuation * dist * dist);\n",
                L);
        } else {
            s += fmt::format("    L = normalize({}.position.xyz);\n", L);
        }
        if (k.spot_lights & (1u << i)) {
            s += fmt::format("    float sd = dot(-L, normalize({}.spotDirection));\n", L);
            s += fmt::format(
                "    att *= sd >= {0}.spotCosCutoff ? pow(max(sd, 0.0), {0}.spotExponent) : 0.0;\n",
                L);
        }
        s += fmt::format("    float ndl = dot({}, L);\n", n);
        s += "    vec3 h = normalize(L + view);\n";
        s += fmt::format("    float ndh = max(dot({}, h), 0.0);\n", n);
        s += fmt::format("    float sf = ndl > 0.0 ? ({0} == 0.0 ? 1.0 : pow(ndh, {0})) : 0.0;\n",
                         shininess);
        s += fmt::format(
            "    {0}_sum += att * ({1}.ambient.rgb * ({2}).rgb + max(ndl, 0.0) * "
            "{1}.diffuse.rgb * ({3}).rgb);\n",
            side, L, material(k, back, "ambient", kAmbient),
            material(k, back, "diffuse", kDiffuse));
        s += fmt::format("    {0}_spec += att * sf * {1}.specular.rgb * ({2}).rgb;\n", side, L,
                         material(k, back, "specular", kSpecular));
        s += "  }\n";
    }
    const std::string alpha = material(k, back, "diffuse", kDiffuse) + ".a";
    if (k.separate_specular) {
        s += fmt::format("  vec4 {0}_prim = vec4({0}_sum, {1});\n", side, alpha);
        s += fmt::format("  vec4 {0}_sec = vec4({0}_spec, 0.0);\n", side);
    } else {
        s += fmt::format("  vec4 {0}_prim = vec4({0}_sum + {0}_spec, {1});\n", side, alpha);
        s += fmt::format("  vec4 {0}_sec = vec4(0.0);\n", side);
    }
    return s;
}

// GL 2.1 §2.11.4: one generated coordinate.
std::string texgen(uint32_t unit, uint32_t coord, uint32_t mode) {
    static const char* comps = "stpq";
    static const char* planes[] = {"S", "T", "R", "Q"};
    const char c = comps[coord];
    switch (mode) {
        case kObjectLinear:
            return fmt::format("  tc.{} = dot(gl_ObjectPlane{}[{}], gl_Vertex);\n", c,
                               planes[coord], unit);
        case kEyeLinear:
            return fmt::format("  tc.{} = dot(gl_EyePlane{}[{}], eye);\n", c, planes[coord], unit);
        case kSphereMap:
            return fmt::format("  tc.{0} = sphere.{0};\n", c);
        case kReflectionMap:
            return fmt::format("  tc.{0} = refl.{1};\n", c, "xyz"[coord < 3 ? coord : 0]);
        case kNormalMap:
            return fmt::format("  tc.{0} = n.{1};\n", c, "xyz"[coord < 3 ? coord : 0]);
        default:
            return "";
    }
}

const char* sampler_type(uint32_t target) {
    switch (target) {
        case kTex1D:
            return "sampler1D";
        case kTex3D:
            return "sampler3D";
        case kTexCube:
            return "samplerCube";
        case kTexRect:
            return "sampler2DRect";
        default:
            return "sampler2D";
    }
}

std::string combine_arg(uint32_t unit, uint32_t src, uint32_t op, bool rgb) {
    std::string x;
    if (src == kTextureSrc)
        x = fmt::format("t{}", unit);
    else if (src >= 0x84C0 && src < 0x84C0 + shader::kCompatTextureUnits)
        x = fmt::format("t{}", src - 0x84C0);
    else if (src == kConstant)
        x = fmt::format("gl_TextureEnvColor[{}]", unit);
    else if (src == kPrimaryColor)
        x = "primary";
    else
        x = "c";
    if (rgb) {
        switch (op) {
            case 0x0301:
                return fmt::format("(vec3(1.0) - {}.rgb)", x);
            case 0x0302:
                return fmt::format("vec3({}.a)", x);
            case 0x0303:
                return fmt::format("vec3(1.0 - {}.a)", x);
            default:
                return x + ".rgb";
        }
    }
    return op == 0x0303 || op == 0x0301 ? fmt::format("(1.0 - {}.a)", x) : x + ".a";
}

std::string combine_func(uint32_t f, const std::string& a0, const std::string& a1,
                         const std::string& a2, bool rgb) {
    switch (f) {
        case kReplace:
            return a0;
        case kAdd:
            return fmt::format("({} + {})", a0, a1);
        case kAddSigned:
            return fmt::format("({} + {} - 0.5)", a0, a1);
        case kInterpolate:
            return fmt::format("({0} * {2} + {1} * (1.0 - {2}))", a0, a1, a2);
        case kSubtract:
            return fmt::format("({} - {})", a0, a1);
        case kDot3Rgb:
        case kDot3Rgba: {
            const std::string d = fmt::format("4.0 * dot({} - vec3(0.5), {} - vec3(0.5))", a0, a1);
            return rgb ? fmt::format("vec3({})", d) : d;
        }
        default:  // GL_MODULATE
            return fmt::format("({} * {})", a0, a1);
    }
}

// GL 2.1 Table 3.22 (and 3.23, 3.24 for GL_COMBINE): texture unit `u`'s
// environment, from the previous colour c and the unit's texel t<u>.
std::string tex_env(const FfKey& k, uint32_t u) {
    const FfTexEnv& e = k.env[u];
    const uint32_t base = k.tex_base[u];
    const std::string t = fmt::format("t{}", u);
    const std::string cc = fmt::format("gl_TextureEnvColor[{}]", u);
    std::string rgb = "c.rgb", a = "c.a";
    const bool has_rgb = base != kAlpha, has_a = base != kRgb && base != kLuminance;
    switch (e.mode) {
        case kReplace:
            if (has_rgb) rgb = t + ".rgb";
            if (has_a) a = t + ".a";
            break;
        case kDecal:
            if (base == kRgb)
                rgb = t + ".rgb";
            else if (base == kRgba)
                rgb = fmt::format("mix(c.rgb, {0}.rgb, {0}.a)", t);
            break;
        case kBlend:
            if (has_rgb) rgb = fmt::format("mix(c.rgb, {}.rgb, {}.rgb)", cc, t);
            if (base == kIntensity)
                a = fmt::format("mix(c.a, {}.a, {}.a)", cc, t);
            else if (has_a)
                a = fmt::format("c.a * {}.a", t);
            break;
        case kAdd:
            if (has_rgb) rgb = fmt::format("c.rgb + {}.rgb", t);
            if (base == kIntensity)
                a = fmt::format("c.a + {}.a", t);
            else if (has_a)
                a = fmt::format("c.a * {}.a", t);
            break;
        case kCombine: {
            auto args = [&](bool is_rgb) {
                std::array<std::string, 3> x;
                for (uint32_t i = 0; i < 3; ++i)
                    x[i] = combine_arg(u, is_rgb ? e.src_rgb[i] : e.src_alpha[i],
                                       is_rgb ? e.op_rgb[i] : e.op_alpha[i], is_rgb);
                return x;
            };
            const auto r = args(true), al = args(false);
            rgb = fmt::format("{} * {:.1f}", combine_func(e.combine_rgb, r[0], r[1], r[2], true),
                              e.rgb_scale);
            a = e.combine_rgb == kDot3Rgba
                    ? fmt::format("({}).r", rgb)
                    : fmt::format("{} * {:.1f}",
                                  combine_func(e.combine_alpha, al[0], al[1], al[2], false),
                                  e.alpha_scale);
            break;
        }
        default:  // GL_MODULATE
            if (has_rgb) rgb = fmt::format("c.rgb * {}.rgb", t);
            if (has_a) a = fmt::format("c.a * {}.a", t);
            break;
    }
    return fmt::format("  {{ vec3 rgb = {}; float a = {}; c = clamp(vec4(rgb, a), 0.0, 1.0); }}\n",
                       rgb, a);
}

}  // namespace

std::string FfKey::text() const {
    std::string s =
        fmt::format("v{}f{}l{}{}{}{}{}{}:{}:{}:{}:{:x}:{:x}", vertex, fragment, lighting, two_side,
                    local_viewer, separate_specular, normalize, rescale_normal, lights,
                    local_lights, spot_lights, color_material, color_material_face);
    for (const auto& u : texgen) s += fmt::format("g{:x},{:x},{:x},{:x}", u[0], u[1], u[2], u[3]);
    s += fmt::format("p{}f{:x}{}x{}", point_size, fog, fog_coord_attrib, int(pixels));
    for (uint32_t u = 0; u < tex_target.size(); ++u) {
        if (!tex_target[u]) continue;
        const FfTexEnv& e = env[u];
        s += fmt::format("t{}:{:x}:{:x}:{:x}", u, tex_target[u], tex_base[u], e.mode);
        if (e.mode == kCombine)
            s += fmt::format(":{:x}{:x}{:x}{:x}{:x}{:x}{:x}{:x}{:x}{:x}{:x}{:x}{:x}{:x}{}{}",
                             e.combine_rgb, e.combine_alpha, e.src_rgb[0], e.src_rgb[1],
                             e.src_rgb[2], e.src_alpha[0], e.src_alpha[1], e.src_alpha[2],
                             e.op_rgb[0], e.op_rgb[1], e.op_rgb[2], e.op_alpha[0], e.op_alpha[1],
                             e.op_alpha[2], e.rgb_scale, e.alpha_scale);
    }
    s += fmt::format("c{}s{}a{:x}r{:x}", color_sum, flat, alpha_func, coord_replace);
    return s;
}

std::string ff_sampler_name(uint32_t unit) {
    return fmt::format("gs_ff_tex{}", unit);
}

std::string ff_vertex_shader(const FfKey& k, bool user_fs) {
    std::string s = "#version 130\n";
    const char* interp = k.flat ? "flat " : "";
    if (!user_fs) {
        s += fmt::format(
            "{0}out vec4 gs_ff_fc;\n{0}out vec4 gs_ff_bc;\n{0}out vec4 gs_ff_fs;\n"
            "{0}out vec4 gs_ff_bs;\nout float gs_ff_fog;\n",
            interp);
        s += fmt::format("out vec4 gs_ff_tc[{}];\n", shader::kCompatTextureCoords);
    }
    s += "void main() {\n";
    s += "  vec4 eye = gl_ModelViewMatrix * gl_Vertex;\n";
    s += "  gl_Position = ftransform();\n";
    s += "  gl_ClipVertex = eye;\n";
    s += "  vec3 ecPos = eye.xyz / eye.w;\n";
    if (needs_normal(k)) {
        s += "  vec3 n = gl_NormalMatrix * gl_Normal;\n";
        if (k.normalize)
            s += "  n = normalize(n);\n";
        else if (k.rescale_normal)
            s += "  n *= gl_NormalScale;\n";
    }
    std::string front = "gl_Color", back = "gl_Color", front2 = "gl_SecondaryColor",
                back2 = "gl_SecondaryColor";
    if (k.lighting) {
        s += k.local_viewer ? "  vec3 view = -normalize(ecPos);\n"
                            : "  vec3 view = vec3(0.0, 0.0, 1.0);\n";
        s += lighting(k, false);
        front = "f_prim";
        front2 = "f_sec";
        back = "f_prim";
        back2 = "f_sec";
        if (k.two_side) {
            s += lighting(k, true);
            back = "b_prim";
            back2 = "b_sec";
        }
    }
    const char* fc = user_fs ? "gl_FrontColor" : "gs_ff_fc";
    const char* bc = user_fs ? "gl_BackColor" : "gs_ff_bc";
    const char* fs2 = user_fs ? "gl_FrontSecondaryColor" : "gs_ff_fs";
    const char* bs2 = user_fs ? "gl_BackSecondaryColor" : "gs_ff_bs";
    const char* clamp = user_fs ? "" : "clamp";
    s += fmt::format("  {} = {}({}{});\n", fc, clamp, front, user_fs ? "" : ", 0.0, 1.0");
    s += fmt::format("  {} = {}({}{});\n", bc, clamp, back, user_fs ? "" : ", 0.0, 1.0");
    s += fmt::format("  {} = {}({}{});\n", fs2, clamp, front2, user_fs ? "" : ", 0.0, 1.0");
    s += fmt::format("  {} = {}({}{});\n", bs2, clamp, back2, user_fs ? "" : ", 0.0, 1.0");
    // Texture coordinates: every unit for a user fragment shader (it may read
    // any), the enabled ones for the generated one.
    for (uint32_t u = 0; u < shader::kCompatTextureCoords; ++u) {
        if (!user_fs && (u >= k.tex_target.size() || !k.tex_target[u])) continue;
        s += fmt::format("  {{\n  vec4 tc = gl_MultiTexCoord{};\n", u);
        const bool sphere = any_texgen(k, u, kSphereMap), refl = any_texgen(k, u, kReflectionMap);
        if (sphere || refl) {
            // GL 2.1 §2.11.4: r = u - 2 n (n . u), u the unit eye vector.
            s += "  vec3 uv = normalize(ecPos);\n  vec3 refl = reflect(uv, n);\n";
            if (sphere)
                s += "  float m = 2.0 * sqrt(refl.x * refl.x + refl.y * refl.y + (refl.z + 1.0) * "
                     "(refl.z + 1.0));\n  vec2 sphere = refl.xy / m + 0.5;\n";
        }
        for (uint32_t c = 0; c < 4; ++c) s += texgen(u, c, k.texgen[u][c]);
        s += fmt::format("  {}[{}] = gl_TextureMatrix[{}] * tc;\n  }}\n",
                         user_fs ? "gl_TexCoord" : "gs_ff_tc", u, u);
    }
    // GL 2.1 §3.10: the fog coordinate, or the distance to the eye
    // (approximated by |z_e|, as Mesa does).
    s += fmt::format("  {} = {};\n", user_fs ? "gl_FogFragCoord" : "gs_ff_fog",
                     k.fog_coord_attrib ? "gl_FogCoord" : "abs(ecPos.z)");
    if (k.point_size)
        s += "  float pd = length(ecPos);\n"
             "  gl_PointSize = clamp(gl_Point.size * "
             "inversesqrt(gl_Point.distanceConstantAttenuation + "
             "gl_Point.distanceLinearAttenuation * pd + gl_Point.distanceQuadraticAttenuation * pd "
             "* "
             "pd), gl_Point.sizeMin, gl_Point.sizeMax);\n";
    s += "}\n";
    return s;
}

std::string ff_fragment_shader(const FfKey& k, bool user_vs) {
    std::string s = "#version 130\n";
    const char* interp = k.flat ? "flat " : "";
    if (!user_vs) {
        s += fmt::format(
            "{0}in vec4 gs_ff_fc;\n{0}in vec4 gs_ff_bc;\n{0}in vec4 gs_ff_fs;\n"
            "{0}in vec4 gs_ff_bs;\nin float gs_ff_fog;\n",
            interp);
        s += fmt::format("in vec4 gs_ff_tc[{}];\n", shader::kCompatTextureCoords);
    }
    for (uint32_t u = 0; u < k.tex_target.size(); ++u)
        if (k.tex_target[u])
            s += fmt::format("uniform {} {};\n", sampler_type(k.tex_target[u]), ff_sampler_name(u));
    if (k.alpha_func != 0x0207) s += fmt::format("uniform float {};\n", kFfAlphaRef);
    if (k.pixels != FfKey::Pixels::None)
        s += fmt::format("uniform sampler2D {};\nuniform vec4 {};\nuniform vec2 {};\n", kFfPixels,
                         kFfPixelRect, kFfPixelSize);
    s += "void main() {\n";
    if (k.pixels != FfKey::Pixels::None) {
        // GL 2.1 §3.6.4: group (n, m) makes the fragments whose centres lie
        // in the rectangle from (xr + zx n, yr + zy m) to (xr + zx (n + 1),
        // yr + zy (m + 1)), or on its bottom or left edge.
        s += fmt::format(
            "  vec2 gs_t = (gl_FragCoord.xy - {0}.xy) / {0}.zw;\n"
            "  vec2 gs_n = mix(ceil(gs_t) - 1.0, floor(gs_t), step(0.0, {0}.zw));\n"
            "  if (any(lessThan(gs_n, vec2(0.0))) || any(greaterThanEqual(gs_n, {1}))) "
            "discard;\n"
            "  vec4 gs_group = texelFetch({2}, ivec2(gs_n), 0);\n",
            kFfPixelRect, kFfPixelSize, kFfPixels);
        if (k.pixels == FfKey::Pixels::Bitmap) s += "  if (gs_group.r == 0.0) discard;\n";
        // §3.6.4's final conversion: depth values clamped to [0, 1].
        if (k.pixels == FfKey::Pixels::Depth)
            s += "  gl_FragDepth = clamp(gs_group.r, 0.0, 1.0);\n";
    }
    if (k.pixels == FfKey::Pixels::Color) {
        // The group's colour, clamped to [0, 1] (§3.6.4's final conversion).
        s += "  vec4 primary = clamp(gs_group, 0.0, 1.0);\n  vec4 secondary = gl_SecondaryColor;\n";
    } else if (user_vs) {
        s += "  vec4 primary = gl_Color;\n  vec4 secondary = gl_SecondaryColor;\n";
    } else if (k.two_side) {
        s += "  vec4 primary = gl_FrontFacing ? gs_ff_fc : gs_ff_bc;\n"
             "  vec4 secondary = gl_FrontFacing ? gs_ff_fs : gs_ff_bs;\n";
    } else {
        s += "  vec4 primary = gs_ff_fc;\n  vec4 secondary = gs_ff_fs;\n";
    }
    const char* tc = user_vs ? "gl_TexCoord" : "gs_ff_tc";
    for (uint32_t u = 0; u < k.tex_target.size(); ++u) {
        if (!k.tex_target[u]) continue;
        if (k.coord_replace & (1u << u))
            s += fmt::format("  vec4 t{0} = texture({1}, gl_PointCoord);\n", u, ff_sampler_name(u));
        else if (k.tex_target[u] == kTexCube)
            s += fmt::format("  vec4 t{0} = texture({1}, {2}[{0}].xyz);\n", u, ff_sampler_name(u),
                             tc);
        else if (k.tex_target[u] == kTex3D)
            s += fmt::format("  vec4 t{0} = textureProj({1}, {2}[{0}]);\n", u, ff_sampler_name(u),
                             tc);
        else if (k.tex_target[u] == kTex1D)
            s += fmt::format("  vec4 t{0} = textureProj({1}, {2}[{0}].xw);\n", u,
                             ff_sampler_name(u), tc);
        else
            s += fmt::format("  vec4 t{0} = textureProj({1}, {2}[{0}].xyw);\n", u,
                             ff_sampler_name(u), tc);
    }
    s += "  vec4 c = primary;\n";
    for (uint32_t u = 0; u < k.tex_target.size(); ++u)
        if (k.tex_target[u]) s += tex_env(k, u);
    if (k.color_sum) s += "  c.rgb = clamp(c.rgb + secondary.rgb, 0.0, 1.0);\n";
    if (k.fog) {
        const std::string z = user_vs ? "gl_FogFragCoord" : "gs_ff_fog";
        if (k.fog == kLinear)
            s += fmt::format("  float f = (gl_Fog.end - {}) * gl_Fog.scale;\n", z);
        else if (k.fog == kExp)
            s += fmt::format("  float f = exp(-gl_Fog.density * {});\n", z);
        else
            s += fmt::format("  float f = exp(-(gl_Fog.density * {0}) * (gl_Fog.density * {0}));\n",
                             z);
        s += "  c.rgb = mix(gl_Fog.color.rgb, c.rgb, clamp(f, 0.0, 1.0));\n";
    }
    if (k.alpha_func != 0x0207) {
        static const char* ops[] = {"false", "<", "==", "<=", ">", "!=", ">=", "true"};
        const uint32_t f = k.alpha_func - 0x0200;  // GL_NEVER .. GL_ALWAYS
        if (f == 0)
            s += "  discard;\n";
        else if (f < 7)
            s += fmt::format("  if (!(c.a {} {})) discard;\n", ops[f], kFfAlphaRef);
    }
    s += "  gl_FragColor = c;\n}\n";
    return s;
}

}  // namespace gpusim::driver
