#pragma once

// A parameter with a fixed set of values: GPUSIM_CHOICE(Name, A, B, ...)
// declares `enum class Name { A, B, ... }` and its names ("a", "b", ...,
// the enumerators lower-cased), from one place. The config parses, checks
// and prints a choice by those names; the model compares the enum.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace gpusim::config {

template <typename E>
struct ChoiceTraits;  // specialised by GPUSIM_CHOICE

// "Lru, Fifo" -> {"lru", "fifo"}.
std::vector<std::string> choice_names_of(std::string_view enumerators);

template <typename E>
const std::vector<std::string>& choice_names() {
    static const std::vector<std::string> names = choice_names_of(ChoiceTraits<E>::kEnumerators);
    return names;
}

template <typename E>
const std::string& choice_name(E e) {
    return choice_names<E>().at(static_cast<size_t>(e));
}

// "a, b or c": for messages and for `gpusim config --list`.
std::string choice_list(const std::vector<std::string>& names);

#define GPUSIM_CHOICE(Name, ...)                                       \
    enum class Name : uint8_t { __VA_ARGS__ };                         \
    template <>                                                        \
    struct ChoiceTraits<Name> {                                        \
        static constexpr std::string_view kEnumerators = #__VA_ARGS__; \
    };

GPUSIM_CHOICE(Fidelity, Functional, Approximate, Detailed, Adaptive)
GPUSIM_CHOICE(Sampling, None, Frames, Draws)
GPUSIM_CHOICE(Scheduler, Lrr, Gto)
GPUSIM_CHOICE(AnisoFilter, Ewa, Probes)
GPUSIM_CHOICE(Replacement, Lru, Fifo)
GPUSIM_CHOICE(PagePolicy, Open, Closed)

}  // namespace gpusim::config
