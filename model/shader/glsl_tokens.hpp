#pragma once

// A GLSL tokenizer that keeps every byte of its input: concatenating the
// tokens' text gives the source back. The upgrade pass rewrites tokens and
// must not move any line, so compiler messages keep the shader's own line
// numbers.

#include <string>
#include <string_view>
#include <vector>

namespace gpusim::shader {

struct Token {
    enum class Kind {
        Identifier,
        Number,
        Punct,
        Space,      // spaces, tabs and comments without newlines
        Newline,    // one line break (comments spanning lines end in these)
        Directive,  // a whole preprocessor line, without its newline
    };
    Kind kind;
    std::string text;
    int line;  // 1-based line of the token's first byte

    bool is(std::string_view s) const { return text == s; }
    bool is_ident() const { return kind == Kind::Identifier; }
    bool blank() const { return kind == Kind::Space || kind == Kind::Newline; }
};

std::vector<Token> tokenize(std::string_view source);

std::string join(const std::vector<Token>& tokens);

}  // namespace gpusim::shader
