#include "config/value.h"

#include <yaml-cpp/yaml.h>

#include "core/error.h"

namespace lidarpr::config {

std::string Source::describe() const {
  if (line <= 0) return origin;
  return fmt::format("{}:{}:{}", origin, line, column);
}

Value Value::null(Source source) {
  Value value;
  value.source_ = std::move(source);
  return value;
}

Value Value::scalar(std::string text, Source source, bool quoted) {
  Value value;
  value.kind_ = Kind::kScalar;
  value.text_ = std::move(text);
  value.quoted_ = quoted;
  value.source_ = std::move(source);
  return value;
}

Value Value::sequence(Source source) {
  Value value;
  value.kind_ = Kind::kSequence;
  value.source_ = std::move(source);
  return value;
}

Value Value::map(Source source) {
  Value value;
  value.kind_ = Kind::kMap;
  value.source_ = std::move(source);
  return value;
}

const char* Value::kind_name(Kind kind) {
  switch (kind) {
    case Kind::kNull:
      return "null";
    case Kind::kScalar:
      return "a scalar";
    case Kind::kSequence:
      return "a list";
    case Kind::kMap:
      return "a mapping";
  }
  return "?";
}

const Value* Value::find(const std::string& key) const {
  for (const auto& [name, value] : entries_) {
    if (name == key) return &value;
  }
  return nullptr;
}

Value* Value::find(const std::string& key) {
  return const_cast<Value*>(static_cast<const Value*>(this)->find(key));
}

Value& Value::set(const std::string& key, Value value) {
  Source key_source = value.source();
  return set(key, std::move(value), std::move(key_source));
}

Value& Value::set(const std::string& key, Value value, Source key_source) {
  if (kind_ != Kind::kMap) throw InternalError("Value::set on a non-map");
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    if (entries_[i].first == key) {
      entries_[i].second = std::move(value);
      key_sources_[i] = std::move(key_source);
      return entries_[i].second;
    }
  }
  entries_.emplace_back(key, std::move(value));
  key_sources_.push_back(std::move(key_source));
  return entries_.back().second;
}

const Source& Value::key_source(const std::string& key) const {
  for (std::size_t i = 0; i < entries_.size() && i < key_sources_.size(); ++i) {
    if (entries_[i].first == key) return key_sources_[i];
  }
  return source_;
}

bool Value::erase(const std::string& key) {
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    if (entries_[i].first == key) {
      entries_.erase(entries_.begin() + static_cast<std::ptrdiff_t>(i));
      key_sources_.erase(key_sources_.begin() + static_cast<std::ptrdiff_t>(i));
      return true;
    }
  }
  return false;
}

void Value::merge(const Value& overlay) {
  if (kind_ == Kind::kMap && overlay.kind_ == Kind::kMap) {
    for (const auto& [key, value] : overlay.entries_) {
      if (Value* existing = find(key)) {
        existing->merge(value);
      } else {
        set(key, value, overlay.key_source(key));
      }
    }
    return;
  }
  *this = overlay;
}

std::string Value::brief() const {
  switch (kind_) {
    case Kind::kNull:
      return "null";
    case Kind::kScalar:
      return text_;
    case Kind::kSequence: {
      std::vector<std::string> parts;
      for (const auto& item : items_) parts.push_back(item.brief());
      return fmt::format("[{}]", fmt::join(parts, ", "));
    }
    case Kind::kMap: {
      std::vector<std::string> parts;
      for (const auto& [key, value] : entries_) parts.push_back(key + ": " + value.brief());
      return fmt::format("{{{}}}", fmt::join(parts, ", "));
    }
  }
  return "";
}

namespace {

Source source_of(const YAML::Node& node, const std::string& origin) {
  const YAML::Mark mark = node.Mark();
  if (mark.is_null()) return Source{origin, 0, 0};
  return Source{origin, mark.line + 1, mark.column + 1};
}

Value from_yaml(const YAML::Node& node, const std::string& origin) {
  Source source = source_of(node, origin);
  switch (node.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      return Value::null(std::move(source));
    case YAML::NodeType::Scalar:
      // yaml-cpp tags quoted scalars "!" and plain ones "?".
      return Value::scalar(node.Scalar(), std::move(source), node.Tag() == "!");
    case YAML::NodeType::Sequence: {
      Value list = Value::sequence(std::move(source));
      for (const auto& item : node) list.items().push_back(from_yaml(item, origin));
      return list;
    }
    case YAML::NodeType::Map: {
      Value map = Value::map(std::move(source));
      for (const auto& entry : node) {
        if (!entry.first.IsScalar()) {
          fail("{}: mapping keys must be plain names", source_of(entry.first, origin).describe());
        }
        const std::string key = entry.first.Scalar();
        if (map.find(key) != nullptr) {
          fail("{}: duplicate key '{}'", source_of(entry.first, origin).describe(), key);
        }
        map.set(key, from_yaml(entry.second, origin), source_of(entry.first, origin));
      }
      return map;
    }
  }
  return Value::null(std::move(source));
}

void emit(YAML::Emitter& out, const Value& value) {
  switch (value.kind()) {
    case Value::Kind::kNull:
      out << YAML::Null;
      break;
    case Value::Kind::kScalar:
      if (value.quoted()) {
        out << YAML::DoubleQuoted << value.text();
      } else {
        out << value.text();
      }
      break;
    case Value::Kind::kSequence: {
      // Lists of scalars read best inline: "splits: [00, 02]".
      bool flat = true;
      for (const auto& item : value.items()) flat = flat && (item.is_scalar() || item.is_null());
      if (flat) out << YAML::Flow;
      out << YAML::BeginSeq;
      for (const auto& item : value.items()) emit(out, item);
      out << YAML::EndSeq;
      break;
    }
    case Value::Kind::kMap:
      if (value.entries().empty()) out << YAML::Flow;
      out << YAML::BeginMap;
      for (const auto& [key, item] : value.entries()) {
        out << YAML::Key << key << YAML::Value;
        emit(out, item);
      }
      out << YAML::EndMap;
      break;
  }
}

}  // namespace

Value parse_yaml(const std::string& text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& error) {
    fail("{}:{}:{}: invalid YAML: {}", origin, error.mark.line + 1, error.mark.column + 1,
         error.msg);
  }
  return from_yaml(root, origin);
}

std::string to_yaml(const Value& value) {
  YAML::Emitter out;
  out.SetIndent(2);
  emit(out, value);
  return std::string(out.c_str()) + "\n";
}

}  // namespace lidarpr::config
