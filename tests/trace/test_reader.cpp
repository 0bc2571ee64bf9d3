// The apitrace reader against docs/FORMAT.markdown: hand-assembled byte
// streams (independent of our writer), every value type, signature reuse,
// chunk boundaries, the version-6 header, and round trips of the committed
// captures through our writer.

#include <gtest/gtest.h>
#include <snappy.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/error.hpp"
#include "support/paths.hpp"
#include "trace/parser.hpp"
#include "trace/writer.hpp"

using namespace gpusim;
using namespace gpusim::trace;

namespace {

std::filesystem::path tmp_path(const std::string& name) {
    auto dir = std::filesystem::temp_directory_path() / "gpusim_trace_tests";
    std::filesystem::create_directories(dir);
    return dir / name;
}

// Raw (uncompressed) trace bytes, assembled by hand from the grammar.
struct Raw {
    std::string b;
    Raw& byte(uint8_t x) {
        b.push_back(static_cast<char>(x));
        return *this;
    }
    // "uint: variable-length, 7 bits per byte, little-endian, MSB set when
    // more bytes follow".
    Raw& uint(uint64_t v) {
        do {
            uint8_t c = v & 0x7f;
            v >>= 7;
            if (v) c |= 0x80;
            byte(c);
        } while (v);
        return *this;
    }
    Raw& str(const std::string& s) {
        uint(s.size());
        b += s;
        return *this;
    }
    Raw& f32(float f) {
        char c[4];
        std::memcpy(c, &f, 4);
        b.append(c, 4);
        return *this;
    }
    Raw& f64(double d) {
        char c[8];
        std::memcpy(c, &d, 8);
        b.append(c, 8);
        return *this;
    }
};

// Writes `raw` as an apitrace snappy file, cut into chunks of `chunk` bytes.
void write_snappy(const std::filesystem::path& p, const std::string& raw, size_t chunk = 1 << 20) {
    std::ofstream out(p, std::ios::binary);
    out.write("at", 2);
    for (size_t at = 0; at < raw.size(); at += chunk) {
        std::string c;
        snappy::Compress(raw.data() + at, std::min(chunk, raw.size() - at), &c);
        uint32_t n = static_cast<uint32_t>(c.size());
        unsigned char len[4] = {static_cast<unsigned char>(n), static_cast<unsigned char>(n >> 8),
                                static_cast<unsigned char>(n >> 16),
                                static_cast<unsigned char>(n >> 24)};
        out.write(reinterpret_cast<char*>(len), 4);
        out.write(c.data(), static_cast<std::streamsize>(c.size()));
    }
}

// A version-6 header with one property.
Raw header6() {
    Raw r;
    r.uint(6).uint(6).str("process.name").str("/usr/bin/test").str("");
    return r;
}

// The calls point at signatures the parser owns, so it is kept with them.
struct Parsed {
    std::unique_ptr<Parser> parser;
    std::vector<Call> calls;
    size_t size() const { return calls.size(); }
    const Call& operator[](size_t i) const { return calls[i]; }
};

Parsed read_all(const std::filesystem::path& p) {
    Parsed out{std::make_unique<Parser>(p.string()), {}};
    Call c;
    while (out.parser->next(c)) out.calls.push_back(std::move(c));
    return out;
}

}  // namespace

TEST(TraceReader, Version6HeaderAndProperties) {
    Raw r = header6();
    // enter: thread 0, new signature 0 "glFlush" with no arguments; leave.
    r.byte(0x00).uint(0).uint(0).str("glFlush").uint(0).byte(0x00);
    r.byte(0x01).uint(0).byte(0x00);
    auto p = tmp_path("v6.trace");
    write_snappy(p, r.b);
    Parser parser(p.string());
    EXPECT_EQ(parser.version(), 6u);
    EXPECT_EQ(parser.semantic_version(), 6u);
    ASSERT_EQ(parser.properties().count("process.name"), 1u);
    EXPECT_EQ(parser.properties().at("process.name"), "/usr/bin/test");
    Call c;
    ASSERT_TRUE(parser.next(c));
    EXPECT_EQ(c.name(), "glFlush");
    EXPECT_EQ(c.no, 0u);
    EXPECT_FALSE(parser.next(c));
}

TEST(TraceReader, EveryValueType) {
    Raw r = header6();
    // glTest(a..o): one argument per value type of FORMAT.markdown.
    const std::vector<std::string> names = {"null", "f",   "t",    "neg", "pos", "flt",
                                            "dbl",  "str", "blob", "en",  "bm",  "arr",
                                            "st",   "ptr", "repr", "wstr"};
    r.byte(0x00).uint(0).uint(0).str("glTest").uint(names.size());
    for (const auto& n : names) r.str(n);
    uint64_t a = 0;
    r.byte(0x01).uint(a++).byte(0x00);                                // null
    r.byte(0x01).uint(a++).byte(0x01);                                // false
    r.byte(0x01).uint(a++).byte(0x02);                                // true
    r.byte(0x01).uint(a++).byte(0x03).uint(300);                      // -300
    r.byte(0x01).uint(a++).byte(0x04).uint(1ull << 40);               // 2^40
    r.byte(0x01).uint(a++).byte(0x05).f32(1.5f);                      // float
    r.byte(0x01).uint(a++).byte(0x06).f64(-2.25);                     // double
    r.byte(0x01).uint(a++).byte(0x07).str("hello");                   // string
    r.byte(0x01).uint(a++).byte(0x08).str(std::string("\0\1\2", 3));  // blob
    // enum: sig id 0 with two name/value pairs, then the value.
    r.byte(0x01)
        .uint(a++)
        .byte(0x09)
        .uint(0)
        .uint(2)
        .str("GL_LESS")
        .byte(0x04)
        .uint(0x201)
        .str("GL_NEVER")
        .byte(0x04)
        .uint(0x200)
        .byte(0x04)
        .uint(0x201);
    // bitmask: sig id 0 with two flags, value 3.
    r.byte(0x01).uint(a++).byte(0x0a).uint(0).uint(2).str("A").uint(1).str("B").uint(2).uint(3);
    // array of two ints
    r.byte(0x01).uint(a++).byte(0x0b).uint(2).byte(0x04).uint(7).byte(0x03).uint(8);
    // struct: sig id 0 "Point" {x, y}
    r.byte(0x01)
        .uint(a++)
        .byte(0x0c)
        .uint(0)
        .str("Point")
        .uint(2)
        .str("x")
        .str("y")
        .byte(0x04)
        .uint(1)
        .byte(0x04)
        .uint(2);
    r.byte(0x01).uint(a++).byte(0x0d).uint(0xdeadbeef);                           // opaque pointer
    r.byte(0x01).uint(a++).byte(0x0e).byte(0x07).str("GL_X").byte(0x04).uint(5);  // repr
    r.byte(0x01).uint(a++).byte(0x0f).uint(2).uint(0x263a).uint(0x41);            // wstring
    r.byte(0x00);
    r.byte(0x01).uint(0).byte(0x02).byte(0x04).uint(42).byte(0x00);  // leave with return 42
    auto p = tmp_path("types.trace");
    write_snappy(p, r.b);

    auto calls = read_all(p);
    ASSERT_EQ(calls.size(), 1u);
    const Call& c = calls[0];
    ASSERT_EQ(c.args.size(), names.size());
    EXPECT_EQ(c.sig->arg_names, names);
    using K = Value::Kind;
    EXPECT_EQ(c.args[0].kind(), K::Null);
    EXPECT_EQ(c.args[1].kind(), K::Bool);
    EXPECT_FALSE(c.args[1].as_bool());
    EXPECT_TRUE(c.args[2].as_bool());
    EXPECT_EQ(c.args[3].kind(), K::SInt);
    EXPECT_EQ(c.args[3].as_sint(), -300);
    EXPECT_EQ(c.args[4].kind(), K::UInt);
    EXPECT_EQ(c.args[4].as_uint(), 1ull << 40);
    EXPECT_EQ(c.args[5].kind(), K::Float);
    EXPECT_EQ(c.args[5].as_float(), 1.5f);
    EXPECT_EQ(c.args[6].kind(), K::Double);
    EXPECT_EQ(c.args[6].as_double(), -2.25);
    EXPECT_EQ(c.args[7].bytes(), "hello");
    EXPECT_EQ(c.args[8].kind(), K::Blob);
    EXPECT_EQ(c.args[8].bytes(), std::string("\0\1\2", 3));
    EXPECT_EQ(c.args[9].kind(), K::Enum);
    EXPECT_EQ(c.args[9].to_int(), 0x201);
    EXPECT_EQ(c.args[9].to_string(), "GL_LESS");
    EXPECT_EQ(c.args[10].kind(), K::Bitmask);
    EXPECT_EQ(c.args[10].to_uint(), 3u);
    EXPECT_EQ(c.args[10].to_string(), "A | B");
    ASSERT_EQ(c.args[11].elems().size(), 2u);
    EXPECT_EQ(c.args[11].elems()[0].to_int(), 7);
    EXPECT_EQ(c.args[11].elems()[1].to_int(), -8);
    EXPECT_EQ(c.args[12].kind(), K::Struct);
    EXPECT_EQ(c.args[12].struct_sig()->name, "Point");
    EXPECT_EQ(c.args[12].to_string(), "{x = 1, y = 2}");
    EXPECT_EQ(c.args[13].kind(), K::Pointer);
    EXPECT_EQ(c.args[13].to_uint(), 0xdeadbeefu);
    EXPECT_EQ(c.args[14].kind(), K::Repr);
    EXPECT_EQ(c.args[14].to_int(), 5);  // the machine value
    EXPECT_EQ(c.args[14].to_string(), "\"GL_X\"");
    EXPECT_EQ(c.args[15].kind(), K::WString);
    EXPECT_EQ(c.args[15].wide(), std::u32string(U"\u263aA"));
    ASSERT_TRUE(c.has_ret);
    EXPECT_EQ(c.ret.to_int(), 42);
}

TEST(TraceReader, SignaturesAreDefinedOnceAndReused) {
    Raw r = header6();
    for (int k = 0; k < 3; ++k) {
        r.byte(0x00).uint(0).uint(5);  // signature id 5
        if (k == 0) r.str("glUniform1f").uint(2).str("location").str("v0");
        r.byte(0x01).uint(0).byte(0x04).uint(k);
        // The enum signature is also given only the first time.
        r.byte(0x01).uint(1).byte(0x09).uint(3);
        if (k == 0) r.uint(1).str("GL_ONE").byte(0x04).uint(1);
        r.byte(0x04).uint(1);
        r.byte(0x00);
        r.byte(0x01).uint(k).byte(0x00);
    }
    auto p = tmp_path("sigs.trace");
    write_snappy(p, r.b);
    auto calls = read_all(p);
    ASSERT_EQ(calls.size(), 3u);
    for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(calls[k].no, uint64_t(k));
        EXPECT_EQ(calls[k].name(), "glUniform1f");
        EXPECT_EQ(calls[k].sig, calls[0].sig);
        EXPECT_EQ(calls[k].args[0].to_int(), k);
        EXPECT_EQ(calls[k].args[1].enum_sig(), calls[0].args[1].enum_sig());
        EXPECT_EQ(calls[k].args[1].to_string(), "GL_ONE");
    }
}

TEST(TraceReader, LeaveOrderAcrossThreadsAndFlags) {
    Raw r = header6();
    // Thread 1 enters call 0, thread 2 enters call 1 and leaves first.
    r.byte(0x00).uint(1).uint(0).str("eglWaitGL").uint(0).byte(0x00);
    r.byte(0x00)
        .uint(2)
        .uint(1)
        .str("glViewport")
        .uint(1)
        .str("x")
        .byte(0x01)
        .uint(0)
        .byte(0x04)
        .uint(3)
        .byte(0x05)
        .uint(1)
        .byte(0x00);  // CALL_FLAGS with FLAG_FAKE
    r.byte(0x01).uint(1).byte(0x00);
    r.byte(0x01).uint(0).byte(0x00);
    // A call entered and never left.
    r.byte(0x00).uint(1).uint(0).byte(0x00);
    auto p = tmp_path("threads.trace");
    write_snappy(p, r.b);
    auto calls = read_all(p);
    ASSERT_EQ(calls.size(), 3u);
    EXPECT_EQ(calls[0].no, 1u);
    EXPECT_EQ(calls[0].thread, 2u);
    EXPECT_TRUE(calls[0].flags & Call::Fake);
    EXPECT_EQ(calls[1].no, 0u);
    EXPECT_EQ(calls[1].thread, 1u);
    EXPECT_EQ(calls[2].no, 2u);
    EXPECT_TRUE(calls[2].flags & Call::Incomplete);
}

TEST(TraceReader, OlderVersionsWithoutThreadNumbersAndOldEnums) {
    // Version 2: no properties, enter events without thread numbers, and
    // enum signatures of a single name/value pair.
    Raw r;
    r.uint(2);
    r.byte(0x00).uint(0).str("glEnable").uint(1).str("cap");
    r.byte(0x01).uint(0).byte(0x09).uint(0).str("GL_BLEND").byte(0x04).uint(0x0BE2);
    r.byte(0x03).uint(4);  // CALL_THREAD detail of old versions
    r.byte(0x00);
    r.byte(0x01).uint(0).byte(0x00);
    auto p = tmp_path("v2.trace");
    write_snappy(p, r.b);
    Parser parser(p.string());
    EXPECT_EQ(parser.version(), 2u);
    EXPECT_TRUE(parser.properties().empty());
    Call c;
    ASSERT_TRUE(parser.next(c));
    EXPECT_EQ(c.name(), "glEnable");
    EXPECT_EQ(c.args[0].to_int(), 0x0BE2);
    EXPECT_EQ(c.args[0].to_string(), "GL_BLEND");
    EXPECT_EQ(c.thread, 4u);
}

TEST(TraceReader, BacktraceFramesAreParsedAndReused) {
    Raw r = header6();
    for (int k = 0; k < 2; ++k) {
        r.byte(0x00).uint(0).uint(0);
        if (k == 0) r.str("glFlush").uint(0);
        r.byte(0x04).uint(1).uint(9);  // one frame, id 9
        if (k == 0)
            r.byte(0x01).str("libapp.so").byte(0x02).str("draw").byte(0x04).uint(12).byte(0x00);
        r.byte(0x00);
        r.byte(0x01).uint(k).byte(0x00);
    }
    auto p = tmp_path("bt.trace");
    write_snappy(p, r.b);
    auto calls = read_all(p);
    ASSERT_EQ(calls.size(), 2u);
    ASSERT_EQ(calls[1].backtrace.size(), 1u);
    EXPECT_EQ(calls[1].backtrace[0], calls[0].backtrace[0]);
    EXPECT_EQ(calls[1].backtrace[0]->function, "draw");
    EXPECT_EQ(calls[1].backtrace[0]->line, 12u);
}

TEST(TraceReader, ValuesSpanningChunkBoundaries) {
    // Chunks of 7 bytes: every multi-byte value and the blob straddle chunks.
    Raw r = header6();
    std::string blob(1000, '\0');
    for (size_t k = 0; k < blob.size(); ++k) blob[k] = static_cast<char>(k * 7);
    r.byte(0x00).uint(0).uint(0).str("glBufferData").uint(2).str("size").str("data");
    r.byte(0x01).uint(0).byte(0x04).uint(1000).byte(0x01).uint(1).byte(0x08).str(blob).byte(0x00);
    r.byte(0x01).uint(0).byte(0x02).byte(0x06).f64(3.25).byte(0x00);
    auto p = tmp_path("chunks.trace");
    write_snappy(p, r.b, 7);
    auto calls = read_all(p);
    ASSERT_EQ(calls.size(), 1u);
    EXPECT_EQ(calls[0].args[0].to_int(), 1000);
    EXPECT_EQ(calls[0].args[1].bytes(), blob);
    EXPECT_EQ(calls[0].ret.as_double(), 3.25);

    // Our writer with a tiny chunk size reads back identically.
    auto q = tmp_path("chunks_writer.trace");
    {
        Writer w(q.string(), {{"process.name", "x"}}, 5);
        w.write(calls[0]);
    }
    auto again = read_all(q);
    ASSERT_EQ(again.size(), 1u);
    EXPECT_TRUE(same_call(calls[0], again[0]));
}

TEST(TraceReader, ClearErrorsForOtherContainersAndVersions) {
    auto gz = tmp_path("gz.trace");
    {
        std::ofstream o(gz, std::ios::binary);
        o.write("\x1f\x8b\x08\x00\x00\x00", 6);
    }
    try {
        Parser p(gz.string());
        FAIL() << "gzip trace accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("gzip"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("apitrace repack"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find(gz.string()), std::string::npos) << e.what();
    }
    auto br = tmp_path("brotli.trace");
    {
        std::ofstream o(br, std::ios::binary);
        o.write("\x8b\x02\x80\x06\x00\x00", 6);
    }
    try {
        Parser p(br.string());
        FAIL() << "brotli trace accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("brotli"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("apitrace repack"), std::string::npos) << e.what();
    }
    auto v7 = tmp_path("v7.trace");
    Raw r;
    r.uint(7).uint(7).str("");
    write_snappy(v7, r.b);
    try {
        Parser p(v7.string());
        FAIL() << "version 7 accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("version 7 is newer"), std::string::npos) << e.what();
    }
}

TEST(TraceReader, TruncationInsideACallNamesTheCall) {
    Raw r = header6();
    r.byte(0x00).uint(0).uint(0).str("glTexImage2D").uint(1).str("pixels");
    r.byte(0x01).uint(0).byte(0x08).uint(100).b += std::string(10, 'x');  // blob cut short
    auto p = tmp_path("cut.trace");
    write_snappy(p, r.b);
    try {
        read_all(p);
        FAIL() << "truncated trace accepted";
    } catch (const Error& e) {
        std::string m = e.what();
        EXPECT_NE(m.find("truncated"), std::string::npos) << m;
        EXPECT_NE(m.find("call 0 glTexImage2D"), std::string::npos) << m;
        EXPECT_NE(m.find(p.string()), std::string::npos) << m;
    }
}

// Every committed capture, read, written by our writer and read again, gives
// the same calls.
class CommittedTraceRoundTrip : public ::testing::TestWithParam<test::ManifestEntry> {};

TEST_P(CommittedTraceRoundTrip, ReadWriteRead) {
    const auto& e = GetParam();
    auto out = tmp_path(e.name + ".roundtrip.trace");
    size_t written = 0;
    {
        Parser p(e.trace.string());
        Writer w(out.string(), p.properties());
        Call c;
        while (p.next(c)) {
            w.write(c);
            ++written;
        }
    }
    ASSERT_GT(written, 40u);  // the smallest committed capture (texture-filtering-*) has 61 calls
    Parser p1(e.trace.string()), p2(out.string());
    EXPECT_EQ(p2.properties(), p1.properties());
    Call a, b;
    size_t n = 0;
    while (p1.next(a)) {
        ASSERT_TRUE(p2.next(b)) << "call " << a.no << " missing after the round trip";
        ASSERT_TRUE(same_call(a, b)) << a.to_string() << "\n  vs\n" << b.to_string();
        ++n;
    }
    EXPECT_FALSE(p2.next(b));
    EXPECT_EQ(n, written);
    std::filesystem::remove(out);
}

INSTANTIATE_TEST_SUITE_P(Committed, CommittedTraceRoundTrip,
                         ::testing::ValuesIn(test::committed_traces()),
                         [](const auto& info) { return test::test_name(info.param.name); });
