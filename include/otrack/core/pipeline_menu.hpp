#pragma once
// Pipelines chosen by name: a compiled set of pipeline types, each made by a named function,
// one of them picked at start (from a command line or a config file).
//
//   const auto menu = otrack::pipeline_menu(
//       otrack::named("spheres", [](const Setup& s) { return otrack::sphere_tracker(s.source(), s.camera, s.tool); }),
//       otrack::named("spheres-whole-frame", [](const Setup& s) {
//         return otrack::sphere_tracker(s.source(), s.camera, s.tool, {.windows = {.enabled = false}}); }));
//   auto tracker = menu.make("spheres", setup);           // std::variant of the pipeline types
//   std::visit([](auto& t) { t.run(); }, tracker);        // the one dispatch of the run
//
// The choice is made once: the variant is visited around the whole run, and inside it the
// chosen pipeline's frame loop is the same code as when its type is used directly (no
// dispatch per stage or per frame; bench_spheres measures it).

#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <variant>

namespace otrack {

template <class Make>
struct NamedPipeline {
  std::string_view name;
  Make make;
};

// `make` takes what every entry of one menu takes (a setup of your own) and returns a pipeline.
template <class Make>
constexpr NamedPipeline<Make> named(std::string_view name, Make make) {
  return {name, std::move(make)};
}

template <class... Make>
class PipelineMenu {
  static_assert(sizeof...(Make) >= 1, "otrack::PipelineMenu: name at least one pipeline");

 public:
  explicit PipelineMenu(NamedPipeline<Make>... entries) : entries_(std::move(entries)...) {
    const auto all = names();
    for (std::size_t i = 0; i < all.size(); ++i)
      for (std::size_t j = i + 1; j < all.size(); ++j)
        if (all[i] == all[j]) throw std::invalid_argument("otrack::PipelineMenu: two pipelines named '" + std::string(all[i]) + "'");
  }

  [[nodiscard]] std::array<std::string_view, sizeof...(Make)> names() const {
    return std::apply([](const auto&... e) { return std::array<std::string_view, sizeof...(Make)>{e.name...}; },
                      entries_);
  }
  [[nodiscard]] bool contains(std::string_view name) const {
    for (std::string_view n : names())
      if (n == name) return true;
    return false;
  }

  // The variant make() returns for these arguments: one alternative per entry, in order.
  template <class... Args>
  using variant_for = std::variant<std::invoke_result_t<const Make&, const Args&...>...>;

  // Makes the pipeline named `name`. Throws std::invalid_argument naming the choices.
  template <class... Args>
  variant_for<Args...> make(std::string_view name, const Args&... args) const {
    return make_at<0, Args...>(name, args...);
  }

  // "spheres, spheres-whole-frame, aruco"
  [[nodiscard]] std::string list() const {
    std::string out;
    for (std::string_view n : names()) out += (out.empty() ? "" : ", ") + std::string(n);
    return out;
  }

 private:
  template <std::size_t I, class... Args>
  variant_for<Args...> make_at(std::string_view name, const Args&... args) const {
    if constexpr (I == sizeof...(Make)) {
      throw std::invalid_argument("no pipeline named '" + std::string(name) + "' (there are: " + list() + ")");
    } else {
      const auto& entry = std::get<I>(entries_);
      if (entry.name == name) return variant_for<Args...>(std::in_place_index<I>, entry.make(args...));
      return make_at<I + 1, Args...>(name, args...);
    }
  }

  std::tuple<NamedPipeline<Make>...> entries_;
};

template <class... Make>
PipelineMenu<Make...> pipeline_menu(NamedPipeline<Make>... entries) {
  return PipelineMenu<Make...>(std::move(entries)...);
}

}  // namespace otrack
