#include "shader/glsl_tokens.hpp"

#include <cctype>

namespace gpusim::shader {

namespace {

bool ident_start(char c) {
    return std::isalpha(static_cast<unsigned char>(c)) || c == '_';
}
bool ident_char(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
}

}  // namespace

std::vector<Token> tokenize(std::string_view s) {
    std::vector<Token> out;
    size_t i = 0;
    int line = 1;
    bool line_start = true;  // only blanks so far on this line
    auto push = [&](Token::Kind k, size_t from, size_t to) {
        out.push_back(Token{k, std::string(s.substr(from, to - from)), line});
    };
    while (i < s.size()) {
        char c = s[i];
        if (c == '\n') {
            push(Token::Kind::Newline, i, i + 1);
            ++line;
            ++i;
            line_start = true;
            continue;
        }
        if (c == '\r' || c == ' ' || c == '\t' || c == '\f' || c == '\v') {
            size_t j = i;
            while (j < s.size() &&
                   (s[j] == ' ' || s[j] == '\t' || s[j] == '\r' || s[j] == '\f' || s[j] == '\v'))
                ++j;
            push(Token::Kind::Space, i, j);
            i = j;
            continue;
        }
        if (c == '#' && line_start) {
            // A directive runs to the end of the line, with backslash
            // continuations (which keep their newlines inside the token).
            size_t j = i;
            int lines = 0;
            while (j < s.size() && s[j] != '\n') {
                if (s[j] == '\\' && j + 1 < s.size() && s[j + 1] == '\n') {
                    j += 2;
                    ++lines;
                    continue;
                }
                ++j;
            }
            push(Token::Kind::Directive, i, j);
            line += lines;
            i = j;
            continue;
        }
        line_start = false;
        if (c == '/' && i + 1 < s.size() && s[i + 1] == '/') {
            size_t j = i;
            while (j < s.size() && s[j] != '\n') ++j;
            push(Token::Kind::Space, i, j);
            i = j;
            continue;
        }
        if (c == '/' && i + 1 < s.size() && s[i + 1] == '*') {
            // Split a block comment at its newlines so line counting stays
            // in Newline tokens.
            size_t j = i + 2;
            size_t seg = i;
            while (j < s.size() && !(s[j] == '*' && j + 1 < s.size() && s[j + 1] == '/')) {
                if (s[j] == '\n') {
                    push(Token::Kind::Space, seg, j);
                    push(Token::Kind::Newline, j, j + 1);
                    ++line;
                    seg = j + 1;
                }
                ++j;
            }
            j = std::min(s.size(), j + 2);
            push(Token::Kind::Space, seg, j);
            i = j;
            continue;
        }
        if (ident_start(c)) {
            size_t j = i;
            while (j < s.size() && ident_char(s[j])) ++j;
            push(Token::Kind::Identifier, i, j);
            i = j;
            continue;
        }
        if (std::isdigit(static_cast<unsigned char>(c)) ||
            (c == '.' && i + 1 < s.size() && std::isdigit(static_cast<unsigned char>(s[i + 1])))) {
            size_t j = i;
            while (j < s.size()) {
                char d = s[j];
                if (std::isalnum(static_cast<unsigned char>(d)) || d == '.' || d == '_') {
                    ++j;
                } else if ((d == '+' || d == '-') && (s[j - 1] == 'e' || s[j - 1] == 'E') &&
                           !(j >= 2 && (s[i] == '0' && (s[i + 1] == 'x' || s[i + 1] == 'X')))) {
                    ++j;
                } else {
                    break;
                }
            }
            push(Token::Kind::Number, i, j);
            i = j;
            continue;
        }
        // Punctuation: longest match of the GLSL operators.
        static const char* const ops[] = {
            "<<=", ">>=", "++", "--", "<<", ">>", "<=", ">=", "==", "!=", "&&",
            "||",  "^^",  "+=", "-=", "*=", "/=", "%=", "&=", "|=", "^="};
        size_t len = 1;
        for (const char* op : ops) {
            std::string_view o(op);
            if (s.substr(i, o.size()) == o) {
                len = o.size();
                break;
            }
        }
        push(Token::Kind::Punct, i, i + len);
        i += len;
    }
    return out;
}

std::string join(const std::vector<Token>& tokens) {
    std::string out;
    for (const auto& t : tokens) out += t.text;
    return out;
}

}  // namespace gpusim::shader
