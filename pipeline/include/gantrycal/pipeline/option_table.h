#pragma once
// The one option table of the pipeline layer: a name bound once to a typed field of an options
// struct, with its type, help, default and allowed values (the way COLMAP's option manager binds
// names to members). Both sets of options gantrycal reads are tables of it:
//
//   - the stages' (config.cpp, seen through stageRegistry()): `--set stage.param=value`, pipeline
//     files, the configuration echoed in report.json / report.html, and --help;
//   - the simulator's (simulator_options.cpp, simulatorParameters()): the flags of
//     `gantrycal simulate`, its --help, the checks, and truth.yaml's `noise:` keys.
//
// A table is built with typed binders, one statement per option -- number, integer, flag, text,
// numbers (a fixed vector, "X,Y,Z"), choice (of an EnumNames), list (repeatable: every value
// given) and custom (one text read into several fields):
//
//   OptionTable<Options, Syntax> t;
//   t.number("--depth-noise", [](auto& o) -> auto& { return o.render.depth_noise_mm; }, "help")
//       .in("Depth").checkValue(range).record("depth_noise_mm");
//   t.choice("method", member(&O::method), methodNames(), "help");
//
// and read as its rows (Option<Options>): each row parses a text into its field or says why the
// text does not fit (a Refusal), shows the field's value, and may carry a check and a record (the
// value as numbers under a file key). How values are spelled is the table's Syntax, because the
// two users spell them differently and keep their messages: the stages take numbers that must not
// be negative and keep them as echoed ("expected one of a, b"), the simulator's flags take any
// number and comma lists ("--pcd 'x': use a, b or c"). A Syntax is a struct of static functions:
//
//   static Refusal read(const std::string& name, const std::string& text, T& out);  // per type
//   static std::string show(const T& value);                                         // per type
//   template <typename T> static std::string typeName(OptionKind kind, const std::vector<std::string>& choices);
//   static std::string refuseChoice(const std::string& name, const std::string& text,
//                                   const std::vector<std::string>& names);
//
// An enum's names are an EnumNames table, listed once and used by its toString / parse, by
// choices, --help and messages.
#include <Eigen/Core>

#include <cstddef>
#include <functional>
#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace gantrycal::pipeline {

/// Why a text does not fit an option; nullopt: it fits (and the field was set).
using Refusal = std::optional<std::string>;

/// The names joined: "a, b, c" (separator ", ", last ", "), "a, b or c" (last " or "), "a|b|c".
std::string joinNames(const std::vector<std::string>& names, std::string_view separator, std::string_view last);

/// An enum's names, listed once (for an enum of another layer: taken from that layer's own
/// toString), in the order --help and messages list them. Any type with == works (a choice of
/// std::optional<E> lists nullopt under a name of its own).
template <typename E>
class EnumNames {
 public:
  EnumNames() = default;
  /// The names listed here: the enum belongs to the pipeline layer.
  EnumNames(std::initializer_list<std::pair<E, std::string_view>> names) {
    for (const auto& [value, name] : names) add(value, name);
  }
  /// The values listed, named as their own layer names them (calib::toString, filters::toString).
  template <typename Value, typename NameFn>
  static EnumNames of(std::initializer_list<Value> values, NameFn name) {
    EnumNames out;
    for (const Value& v : values) out.add(v, std::string_view(name(v)));
    return out;
  }

  EnumNames& add(E value, std::string_view name) {
    entries_.emplace_back(std::move(value), std::string(name));
    return *this;
  }
  /// Reads a text with the enum's own parser (e.g. calib::parsePolarity, which also takes '-'
  /// for '_') instead of the exact names; still only the values listed are accepted.
  EnumNames& parsedBy(std::function<std::optional<E>(std::string_view)> parse) {
    parse_ = std::move(parse);
    return *this;
  }

  /// The name of `value`, or nullptr when it is not listed.
  const std::string* find(const E& value) const {
    for (const auto& [v, n] : entries_) {
      if (v == value) return &n;
    }
    return nullptr;
  }
  /// The name of `value`; `missing` when it is not listed.
  std::string_view name(const E& value, std::string_view missing = "?") const {
    const std::string* n = find(value);
    return n ? std::string_view(*n) : missing;
  }
  std::optional<E> parse(std::string_view text) const {
    if (parse_) {
      const std::optional<E> v = parse_(text);
      if (v && find(*v)) return v;
      return std::nullopt;
    }
    for (const auto& [v, n] : entries_) {
      if (n == text) return v;
    }
    return std::nullopt;
  }
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& entry : entries_) out.push_back(entry.second);
    return out;
  }

 private:
  std::vector<std::pair<E, std::string>> entries_;
  std::function<std::optional<E>(std::string_view)> parse_;
};

/// What an option takes. The stages' options are boolean, integer, number or choice
/// (ParamType); the simulator's flags also take texts, comma lists of numbers, repeated values
/// and values read into more than one field.
enum class OptionKind { boolean, integer, number, choice, text, numbers, list, custom };

/// An option's value recorded in a file as numbers under a key (truth.yaml's `noise:`).
template <typename Options>
struct NumberRecord {
  std::string key;
  int size = 1;           ///< how many numbers (1: a scalar, otherwise a list)
  bool integer = false;   ///< a whole number (size 1)
  bool optional = false;  ///< may be absent when read (a key newer than some files): the default
  /// Written only when the value differs from the options' in-class default: a feature that is off
  /// leaves the file byte for byte as it was before the feature existed. Such keys are optional.
  bool when_set = false;
  std::function<std::vector<double>(const Options&)> get;
  std::function<void(Options&, const std::vector<double>&)> set;
};

/// Whether a record is always written and read, may be absent when read, or is written only when
/// set (NumberRecord::optional, when_set).
enum class RecordPresence { always, optional, when_set };

/// One row of an option table: a name bound to a field (or to a few, for OptionKind::custom) of
/// `Options`.
template <typename Options>
struct Option {
  std::string name;  ///< as the user writes it: "distance_threshold_mm", "--depth-noise"
  OptionKind type = OptionKind::number;
  std::string type_name;  ///< what a value looks like in --help: "number", "a|b", "FLOAT" (the Syntax's)
  std::string help;
  std::string group;          ///< help section ("" for a table without sections)
  std::string default_value;  ///< the default as --help shows it ("" shows none)
  std::vector<std::string> choices;  ///< OptionKind::choice: the allowed names, in order
  bool repeatable = false;           ///< given once per value (--move, --contact ...)

  /// The field's value as text (as echoed and as --help shows the default); null for options
  /// that are not shown back (lists, values read into several fields).
  std::function<std::string(const Options&)> get;
  /// Parses the texts given (every occurrence for repeatable options, whose values replace the
  /// field's list; otherwise the last) into the field; nothing is written when it refuses.
  std::function<Refusal(Options&, const std::vector<std::string>& texts)> set;
  /// Empty when the options are valid as far as this option goes, otherwise what is wrong and
  /// which option fixes it; null for options without a check of their own.
  std::function<std::string(const Options&)> check;
  /// Recorded in a file as numbers (truth.yaml's `noise:`), or not.
  std::optional<NumberRecord<Options>> record;
};

/// `row` of an options struct held as `member` of `Outer` (a stage's options in PipelineConfig).
template <typename Outer, typename Inner>
Option<Outer> within(const Option<Inner>& row, Inner Outer::*member) {
  Option<Outer> out;
  out.name = row.name;
  out.type = row.type;
  out.type_name = row.type_name;
  out.help = row.help;
  out.group = row.group;
  out.default_value = row.default_value;
  out.choices = row.choices;
  out.repeatable = row.repeatable;
  if (row.get) out.get = [member, get = row.get](const Outer& o) { return get(o.*member); };
  out.set = [member, set = row.set](Outer& o, const std::vector<std::string>& texts) { return set(o.*member, texts); };
  if (row.check) out.check = [member, check = row.check](const Outer& o) { return check(o.*member); };
  if (row.record) {
    const NumberRecord<Inner>& r = *row.record;
    out.record = NumberRecord<Outer>{r.key, r.size, r.integer, r.optional, r.when_set,
                                     [member, get = r.get](const Outer& o) { return get(o.*member); },
                                     [member, set = r.set](Outer& o, const std::vector<double>& v) { set(o.*member, v); }};
  }
  return out;
}

/// The field `m` of an options struct, mutable or const: an accessor for the binders.
template <typename Options, typename T>
auto member(T Options::*m) {
  return [m](auto& options) -> auto& { return options.*m; };
}

namespace option_detail {

template <typename T>
struct IsFixedVector : std::false_type {};
template <typename Scalar, int Rows, int Cols, int Flags, int MaxRows, int MaxCols>
struct IsFixedVector<Eigen::Matrix<Scalar, Rows, Cols, Flags, MaxRows, MaxCols>>
    : std::bool_constant<std::is_same_v<Scalar, double> && Cols == 1 && Rows >= 1> {};

template <typename T>
struct IsOptionalNumber : std::false_type {};
template <>
struct IsOptionalNumber<std::optional<double>> : std::true_type {};

/// The field type an accessor reaches.
template <typename Options, typename Access>
using FieldOf = std::decay_t<decltype(std::declval<Access>()(std::declval<Options&>()))>;

/// An accessor for rows bound to no single field (OptionKind::custom).
struct NoField {};

}  // namespace option_detail

/// What a binder returns: the row just added, to give it a help section, a shown default, a check
/// or a record. Use it in the statement that adds the row (the next row may move the table).
template <typename Options, typename Access = option_detail::NoField>
class OptionBinding {
 public:
  OptionBinding(std::vector<Option<Options>>& rows, Access access) : rows_(rows), index_(rows.size() - 1), access_(access) {}

  /// Listed in help section `group`.
  OptionBinding& in(std::string group) {
    row().group = std::move(group);
    return *this;
  }
  /// Shows `text` as the default in --help (a default computed from other options: "fx").
  OptionBinding& shown(std::string text) {
    row().default_value = std::move(text);
    return *this;
  }
  /// A check on the whole options (several fields, or this one against others); with a check
  /// already there, both run and the first problem is reported.
  OptionBinding& check(std::function<std::string(const Options&)> next) {
    auto& slot = row().check;
    if (!slot) {
      slot = std::move(next);
    } else {
      slot = [first = slot, next = std::move(next)](const Options& o) {
        std::string problem = first(o);
        return problem.empty() ? next(o) : problem;
      };
    }
    return *this;
  }
  /// A check on the field's value: `test(value, name)` says what is wrong or returns "".
  template <typename Test>
  OptionBinding& checkValue(Test test) {
    static_assert(!std::is_same_v<Access, option_detail::NoField>, "checkValue needs a row bound to a field");
    return check([access = access_, test, name = row().name](const Options& o) { return test(access(o), name); });
  }
  /// Recorded as numbers under `key`: the field (a number, a whole number or a fixed vector).
  OptionBinding& record(std::string key, RecordPresence presence = RecordPresence::always) {
    static_assert(!std::is_same_v<Access, option_detail::NoField>, "record(key) needs a row bound to a field");
    using T = option_detail::FieldOf<Options, Access>;
    NumberRecord<Options> r;
    r.key = std::move(key);
    if constexpr (option_detail::IsFixedVector<T>::value) {
      r.size = static_cast<int>(T::RowsAtCompileTime);
      r.get = [access = access_](const Options& o) {
        const T& v = access(o);
        return std::vector<double>(v.data(), v.data() + v.size());
      };
      r.set = [access = access_](Options& o, const std::vector<double>& v) {
        for (Eigen::Index i = 0; i < T::RowsAtCompileTime; ++i) access(o)[i] = v[static_cast<std::size_t>(i)];
      };
    } else {
      static_assert(std::is_arithmetic_v<T>, "a recorded field is a number, a whole number or a fixed vector");
      r.integer = std::is_integral_v<T>;
      r.get = [access = access_](const Options& o) { return std::vector<double>{static_cast<double>(access(o))}; };
      r.set = [access = access_](Options& o, const std::vector<double>& v) { access(o) = static_cast<T>(v[0]); };
    }
    return record(std::move(r), presence);
  }
  /// Recorded as `r` says (a row that reads into several fields).
  OptionBinding& record(NumberRecord<Options> r, RecordPresence presence = RecordPresence::always) {
    r.optional = presence != RecordPresence::always;
    r.when_set = presence == RecordPresence::when_set;
    row().record = std::move(r);
    return *this;
  }

 private:
  Option<Options>& row() { return rows_[index_]; }

  std::vector<Option<Options>>& rows_;
  std::size_t index_;
  Access access_;
};

/// An option table: its rows in the order they were bound (the order they are applied, checked,
/// recorded and listed). `access` arguments are member(&Options::x) or a generic lambda
/// `[](auto& o) -> auto& { return o.nested.x; }` (it serves const and mutable options alike).
template <typename Options, typename Syntax>
class OptionTable {
 public:
  /// A real number (double; std::optional<double> for one whose default follows other options).
  template <typename Access>
  OptionBinding<Options, Access> number(std::string name, Access access, std::string help) {
    using T = option_detail::FieldOf<Options, Access>;
    static_assert(std::is_same_v<T, double> || option_detail::IsOptionalNumber<T>::value, "number binds a double");
    return value(OptionKind::number, std::move(name), access, std::move(help));
  }
  /// A whole number (any integral type but bool).
  template <typename Access>
  OptionBinding<Options, Access> integer(std::string name, Access access, std::string help) {
    using T = option_detail::FieldOf<Options, Access>;
    static_assert(std::is_integral_v<T> && !std::is_same_v<T, bool>, "integer binds a whole number");
    return value(OptionKind::integer, std::move(name), access, std::move(help));
  }
  /// true or false, as the Syntax spells them.
  template <typename Access>
  OptionBinding<Options, Access> flag(std::string name, Access access, std::string help) {
    static_assert(std::is_same_v<option_detail::FieldOf<Options, Access>, bool>, "flag binds a bool");
    return value(OptionKind::boolean, std::move(name), access, std::move(help));
  }
  /// A text taken as given.
  template <typename Access>
  OptionBinding<Options, Access> text(std::string name, Access access, std::string help) {
    static_assert(std::is_same_v<option_detail::FieldOf<Options, Access>, std::string>, "text binds a std::string");
    return value(OptionKind::text, std::move(name), access, std::move(help));
  }
  /// A fixed number of numbers (an Eigen vector: "X,Y,Z").
  template <typename Access>
  OptionBinding<Options, Access> numbers(std::string name, Access access, std::string help) {
    static_assert(option_detail::IsFixedVector<option_detail::FieldOf<Options, Access>>::value,
                  "numbers binds an Eigen vector of doubles");
    return value(OptionKind::numbers, std::move(name), access, std::move(help));
  }

  /// One of `names`. A text that names none is refused as the Syntax words it, or as `refuse(text)`
  /// says when given (an option whose message says more than the names).
  template <typename Access, typename E>
  OptionBinding<Options, Access> choice(std::string name, Access access, EnumNames<E> names, std::string help,
                                        std::function<std::string(const std::string&)> refuse = {}) {
    static_assert(std::is_same_v<option_detail::FieldOf<Options, Access>, E>, "choice binds a field of the names' type");
    Option<Options> row = described(OptionKind::choice, name, std::move(help), names.names());
    const std::string* shown = names.find(access(defaults()));
    row.default_value = shown ? *shown : std::string();
    row.get = [access, names, name](const Options& o) {
      if (const std::string* n = names.find(access(o))) return *n;
      throw std::logic_error("gantrycal: the field table of '" + name + "' has no name for its value");
    };
    row.set = [access, names, name, refuse](Options& o, const std::vector<std::string>& texts) -> Refusal {
      const std::string& text = texts.back();
      if (const std::optional<E> v = names.parse(text)) {
        access(o) = *v;
        return std::nullopt;
      }
      return refuse ? refuse(text) : Syntax::refuseChoice(name, text, names.names());
    };
    return add(std::move(row), access);
  }

  /// Repeatable: every value given is read by `element(name, text, options, item)` (a Refusal;
  /// `options` as set so far, for elements read according to other options), and together they
  /// replace the field's list (its default).
  template <typename Access, typename Element>
  OptionBinding<Options, Access> list(std::string name, Access access, Element element, std::string help) {
    using List = option_detail::FieldOf<Options, Access>;
    Option<Options> row = described(OptionKind::list, name, std::move(help), {});
    row.repeatable = true;
    row.set = [access, element, name](Options& o, const std::vector<std::string>& texts) -> Refusal {
      List items;
      for (const auto& text : texts) {
        typename List::value_type item{};
        if (Refusal why = element(name, text, static_cast<const Options&>(o), item)) return why;
        items.push_back(std::move(item));
      }
      access(o) = std::move(items);
      return std::nullopt;
    };
    return add(std::move(row), access);
  }

  /// One value read into more than one field by `read(name, text, options)` (a Refusal; it
  /// writes nothing when it refuses).
  OptionBinding<Options> custom(std::string name, std::function<Refusal(const std::string&, const std::string&, Options&)> read,
                                std::string help) {
    Option<Options> row = described(OptionKind::custom, name, std::move(help), {});
    row.type_name = Syntax::template typeName<option_detail::NoField>(row.type, row.choices);
    row.set = [read = std::move(read), name](Options& o, const std::vector<std::string>& texts) {
      return read(name, texts.back(), o);
    };
    rows_.push_back(std::move(row));
    return OptionBinding<Options>(rows_, option_detail::NoField{});
  }

  const std::vector<Option<Options>>& options() const { return rows_; }

 private:
  /// The options' in-class defaults: what --help shows and what a row's default is.
  static const Options& defaults() {
    static const Options d{};
    return d;
  }

  static Option<Options> described(OptionKind kind, const std::string& name, std::string help, std::vector<std::string> choices) {
    Option<Options> row;
    row.name = name;
    row.type = kind;
    row.help = std::move(help);
    row.choices = std::move(choices);
    return row;
  }

  /// A row of one value of a type the Syntax reads and shows.
  template <typename Access>
  OptionBinding<Options, Access> value(OptionKind kind, std::string name, Access access, std::string help) {
    using T = option_detail::FieldOf<Options, Access>;
    Option<Options> row = described(kind, name, std::move(help), {});
    row.type_name = Syntax::template typeName<T>(kind, row.choices);
    row.default_value = Syntax::show(access(defaults()));
    row.get = [access](const Options& o) { return Syntax::show(access(o)); };
    row.set = [access, name](Options& o, const std::vector<std::string>& texts) -> Refusal {
      T parsed{};
      if (Refusal why = Syntax::read(name, texts.back(), parsed)) return why;
      access(o) = std::move(parsed);
      return std::nullopt;
    };
    return add(std::move(row), access);
  }

  template <typename Access>
  OptionBinding<Options, Access> add(Option<Options> row, Access access) {
    if (row.type_name.empty()) {
      row.type_name = Syntax::template typeName<option_detail::FieldOf<Options, Access>>(row.type, row.choices);
    }
    rows_.push_back(std::move(row));
    return OptionBinding<Options, Access>(rows_, access);
  }

  std::vector<Option<Options>> rows_;
};

}  // namespace gantrycal::pipeline
