#include "learn/team.hpp"

#include <fmt/format.h>

#include <cstdint>
#include <stdexcept>
#include <string>

#include "critter/error.hpp"

namespace critter::detail {
namespace {

class SoloTeam final : public Team {
 public:
  std::size_t rank() const override { return 0; }
  std::size_t size() const override { return 1; }
  Gathered gather(const Bytes& mine) override {
    Gathered out{mine, {}};
    out.parts.emplace_back(out.bytes);
    return out;
  }
  void broadcast(Bytes&) override {}
};

enum class Failure : std::uint8_t { none, input, internal };

}  // namespace

void Team::send(std::size_t to, const Bytes&) {
  throw std::logic_error(
      fmt::format("rank {} of a team of {} cannot send to rank {}", rank(), size(), to));
}

Bytes Team::receive(std::size_t from) {
  throw std::logic_error(
      fmt::format("rank {} of a team of {} cannot receive from rank {}", rank(), size(), from));
}

Team& solo_team() {
  static SoloTeam team;
  return team;
}

void agree(Team& team, const std::function<void()>& work) {
  if (team.size() == 1) {
    work();
    return;
  }
  Failure failure = Failure::none;
  std::string message;
  try {
    work();
  } catch (const InputError& e) {
    failure = Failure::input;
    message = e.what();
  } catch (const std::exception& e) {
    failure = Failure::internal;
    message = e.what();
  }
  Bytes mine;
  {
    Packer p(mine);
    p.put(failure);
    p.put(std::vector<char>(message.begin(), message.end()));
  }
  const Gathered all = team.gather(mine);
  Bytes verdict;
  if (team.rank() == 0) {
    const auto* chosen = &all.parts.front();
    for (const auto& bytes : all.parts) {
      if (Unpacker(bytes).get<Failure>() != Failure::none) {
        chosen = &bytes;
        break;
      }
    }
    verdict.assign(chosen->begin(), chosen->end());
  }
  team.broadcast(verdict);
  Unpacker u(verdict);
  const auto found = u.get<Failure>();
  std::vector<char> text;
  u.get(text);
  if (found == Failure::input) throw InputError(std::string(text.begin(), text.end()));
  if (found == Failure::internal) throw std::runtime_error(std::string(text.begin(), text.end()));
}

}  // namespace critter::detail
