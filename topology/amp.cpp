#include "topology/amp.h"

#include <algorithm>
#include <array>
#include <bit>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "topology/generators.h"

namespace fracvol::topology {
namespace {

// xoshiro256** seeded by splitmix64: specified bit for bit, unlike std::uniform_int_distribution,
// whose output differs between standard libraries and would make the "fixed seed" a lie.
class Rng {
  public:
    explicit Rng(std::uint64_t seed) {
        for (auto& word : state_) {
            seed += 0x9E3779B97F4A7C15ULL;
            std::uint64_t z = seed;
            z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
            z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
            word = z ^ (z >> 31);
        }
    }
    std::uint64_t next() {
        const std::uint64_t result = std::rotl(state_[1] * 5, 7) * 9;
        const std::uint64_t t = state_[1] << 17;
        state_[2] ^= state_[0];
        state_[3] ^= state_[1];
        state_[1] ^= state_[2];
        state_[0] ^= state_[3];
        state_[2] ^= t;
        state_[3] = std::rotl(state_[3], 45);
        return result;
    }
    // The modulo bias is below 2^-50 for our ranges and, being deterministic, harmless.
    int below(int bound) { return static_cast<int>(next() % static_cast<std::uint64_t>(bound)); }

  private:
    std::array<std::uint64_t, 4> state_{};
};

Graph completeGraph(int nodes) {
    Graph graph(nodes);
    for (int a = 0; a < nodes; ++a) {
        for (int b = a + 1; b < nodes; ++b) graph.addEdge(a, b);
    }
    return graph;
}

// A 4-regular graph held as a link list plus per-node neighbour slots and adjacency bitsets, so
// a link swap is O(1) and the all-pairs distance sum runs on whole words. kWords * 64 >= N.
template <int kWords>
class Searcher {
  public:
    using Bits = std::array<std::uint64_t, kWords>;

    Searcher(int nodes, const AmpSearchOptions& options)
        : n_(nodes),
          options_(options),
          diameterWeight_(static_cast<std::int64_t>(nodes) * nodes * nodes),
          slots_(static_cast<std::size_t>(nodes)),
          adjacent_(static_cast<std::size_t>(nodes)),
          reach_(static_cast<std::size_t>(nodes)),
          nextReach_(static_cast<std::size_t>(nodes)) {}

    std::vector<std::array<int, 2>> run() {
        std::vector<std::array<int, 2>> bestLinks;
        std::int64_t bestCost = std::numeric_limits<std::int64_t>::max();
        for (int restart = 0; restart < options_.restarts; ++restart) {
            Rng rng(options_.seed ^ (0xA5A5A5A5ULL * static_cast<std::uint64_t>(restart + 1)));
            startFromScrambledCirculant(rng);
            const std::int64_t cost = climb(rng);
            // Ties keep the earlier restart, so adding restarts never changes a result for worse.
            if (cost < bestCost) {
                bestCost = cost;
                bestLinks = bestLinks_;
            }
        }
        return bestLinks;
    }

  private:
    // Diameter first, then total distance, as one integer: total < N^3 always. (Also charging
    // the pairs at the diameter's distance, to steer towards a smaller diameter, found nothing
    // better at N = 42..200 and worse totals, so the climb minimises the objective itself.)
    std::int64_t cost(int diameter, std::int64_t total) const {
        return diameter * diameterWeight_ + total;
    }

    // Chordal ring C_N(1, 2): 4-regular and simple for N >= 5. Scrambling it with random swaps
    // gives each restart an independent random 4-regular start.
    void startFromScrambledCirculant(Rng& rng) {
        links_.clear();
        for (auto& s : slots_) s.clear();
        for (auto& a : adjacent_) a.fill(0);
        for (int v = 0; v < n_; ++v) {
            addLink(v, (v + 1) % n_);
            addLink(v, (v + 2) % n_);
        }
        for (int i = 0; i < 20 * n_; ++i) {
            Swap swap;
            if (pickSwap(rng, swap)) applySwap(swap);
        }
    }

    std::int64_t climb(Rng& rng) {
        std::int64_t current = evaluate(std::numeric_limits<std::int64_t>::max());
        std::vector<std::int64_t> history(static_cast<std::size_t>(options_.history), current);
        std::int64_t best = current;
        bestLinks_ = links_;
        for (std::int64_t step = 0; step < options_.stepsPerRestart; ++step) {
            Swap swap;
            if (!pickSwap(rng, swap)) continue;
            auto& remembered = history[static_cast<std::size_t>(step % options_.history)];
            const std::int64_t limit = std::max(current, remembered);
            applySwap(swap);
            const std::int64_t candidate = evaluate(limit);
            if (candidate <= limit) {
                current = candidate;
                if (current < best) {
                    best = current;
                    bestLinks_ = links_;
                }
            } else {
                undoSwap(swap);
            }
            remembered = current;
        }
        return best;
    }

    struct Swap {
        int first = 0, second = 0;  // link indices
        int a = 0, b = 0, c = 0, d = 0;
    };

    // Links (a, b) and (c, d) become (a, c) and (b, d): every degree stays the same.
    bool pickSwap(Rng& rng, Swap& swap) const {
        const int count = static_cast<int>(links_.size());
        swap.first = rng.below(count);
        swap.second = rng.below(count);
        if (swap.first == swap.second) return false;
        swap.a = links_[static_cast<std::size_t>(swap.first)][0];
        swap.b = links_[static_cast<std::size_t>(swap.first)][1];
        swap.c = links_[static_cast<std::size_t>(swap.second)][0];
        swap.d = links_[static_cast<std::size_t>(swap.second)][1];
        if (rng.below(2) != 0) std::swap(swap.c, swap.d);
        if (swap.a == swap.c || swap.a == swap.d || swap.b == swap.c || swap.b == swap.d) {
            return false;
        }
        return !linked(swap.a, swap.c) && !linked(swap.b, swap.d);
    }

    void applySwap(const Swap& s) {
        relink(s.a, s.b, s.c);
        relink(s.b, s.a, s.d);
        relink(s.c, s.d, s.a);
        relink(s.d, s.c, s.b);
        links_[static_cast<std::size_t>(s.first)] = {s.a, s.c};
        links_[static_cast<std::size_t>(s.second)] = {s.b, s.d};
    }

    void undoSwap(const Swap& s) {
        relink(s.a, s.c, s.b);
        relink(s.b, s.d, s.a);
        relink(s.c, s.a, s.d);
        relink(s.d, s.b, s.c);
        links_[static_cast<std::size_t>(s.first)] = {s.a, s.b};
        links_[static_cast<std::size_t>(s.second)] = {s.c, s.d};
    }

    bool linked(int a, int b) const {
        return (adjacent_[static_cast<std::size_t>(a)][static_cast<std::size_t>(b >> 6)] >>
                (b & 63)) &
               1U;
    }
    void setBit(Bits& bits, int v, bool on) {
        const std::uint64_t mask = std::uint64_t{1} << (v & 63);
        auto& word = bits[static_cast<std::size_t>(v >> 6)];
        word = on ? (word | mask) : (word & ~mask);
    }
    void addLink(int a, int b) {
        links_.push_back({a, b});
        slots_[static_cast<std::size_t>(a)].push_back(b);
        slots_[static_cast<std::size_t>(b)].push_back(a);
        setBit(adjacent_[static_cast<std::size_t>(a)], b, true);
        setBit(adjacent_[static_cast<std::size_t>(b)], a, true);
    }
    // Node v's link to `from` now goes to `to`.
    void relink(int v, int from, int to) {
        auto& s = slots_[static_cast<std::size_t>(v)];
        *std::find(s.begin(), s.end(), from) = to;
        setBit(adjacent_[static_cast<std::size_t>(v)], from, false);
        setBit(adjacent_[static_cast<std::size_t>(v)], to, true);
    }

    // cost(diameter, total distance), or a value above `limit` as soon as it is known to exceed it.
    // Grows every node's "within distance d" set one hop per round; the total is the sum over d of
    // the ordered pairs still farther apart than d.
    std::int64_t evaluate(std::int64_t limit) {
        const std::int64_t all = static_cast<std::int64_t>(n_) * n_;
        for (int v = 0; v < n_; ++v) {
            reach_[static_cast<std::size_t>(v)] = adjacent_[static_cast<std::size_t>(v)];
            setBit(reach_[static_cast<std::size_t>(v)], v, true);
        }
        std::int64_t within = n_ + 2 * static_cast<std::int64_t>(links_.size());
        std::int64_t total = all - n_;
        int d = 1;
        while (within < all) {
            total += all - within;
            ++d;
            // Not all pairs are within d - 1, so the diameter is at least d.
            if (cost(d, total) > limit) return limit + 1;
            std::int64_t grown = 0;
            for (int v = 0; v < n_; ++v) {
                Bits next = reach_[static_cast<std::size_t>(v)];
                for (int u : slots_[static_cast<std::size_t>(v)]) {
                    const Bits& r = reach_[static_cast<std::size_t>(u)];
                    for (std::size_t w = 0; w < kWords; ++w) next[w] |= r[w];
                }
                for (std::size_t w = 0; w < kWords; ++w) grown += std::popcount(next[w]);
                nextReach_[static_cast<std::size_t>(v)] = next;
            }
            if (grown == within) return cost(n_ + 1, 0);  // disconnected: worse than any path
            within = grown;
            reach_.swap(nextReach_);
        }
        return cost(d, total);
    }

    int n_;
    AmpSearchOptions options_;
    std::int64_t diameterWeight_;
    std::vector<std::array<int, 2>> links_;
    std::vector<std::array<int, 2>> bestLinks_;
    std::vector<std::vector<int>> slots_;
    std::vector<Bits> adjacent_;
    std::vector<Bits> reach_;
    std::vector<Bits> nextReach_;
};

template <int kWords>
std::vector<std::array<int, 2>> runSearch(int nodes, const AmpSearchOptions& options) {
    Searcher<kWords> searcher(nodes, options);
    return searcher.run();
}

void checkAmpNodes(int nodes) {
    if (nodes < 1 || nodes > kMaxAmpNodes) {
        throw std::invalid_argument("amp supports 1.." + std::to_string(kMaxAmpNodes) +
                                    " nodes, got " + std::to_string(nodes));
    }
}

}  // namespace

MooreBound mooreBound(int nodes, int maxDegree) {
    if (nodes < 1) throw std::invalid_argument("mooreBound: nodes must be >= 1");
    if (maxDegree < 1 && nodes > 1) throw std::invalid_argument("mooreBound: maxDegree < 1");
    MooreBound bound;
    std::int64_t perNode = 0;
    std::int64_t remaining = nodes - 1;
    std::int64_t shell = maxDegree;
    for (int d = 1; remaining > 0; ++d) {
        const std::int64_t here = std::min(shell, remaining);
        perNode += here * d;
        remaining -= here;
        bound.diameter = d;
        shell *= std::max(maxDegree - 1, 1);
    }
    bound.totalDistance = perNode * nodes;
    bound.averageDistance = static_cast<double>(perNode) / nodes;
    return bound;
}

AmpSearchOptions defaultAmpOptions(int nodes) {
    AmpSearchOptions options;
    // Four restarts settle N <= 64 (the paper's sizes) in under half a second each here; above
    // that two keep N = 256 near ten seconds, and extra restarts gained almost nothing.
    options.restarts = nodes <= 64 ? 4 : 2;
    options.stepsPerRestart = 20000 + 2000 * static_cast<std::int64_t>(nodes);
    options.history = 50;
    return options;
}

Graph searchAmp(int nodes, const AmpSearchOptions& options) {
    checkAmpNodes(nodes);
    if (options.restarts < 1 || options.stepsPerRestart < 0 || options.history < 1) {
        throw std::invalid_argument("amp search: restarts and history must be >= 1, steps >= 0");
    }
    if (nodes <= kAmpMaxDegree + 1) return completeGraph(nodes);
    std::vector<std::array<int, 2>> links;
    if (nodes <= 64) {
        links = runSearch<1>(nodes, options);
    } else if (nodes <= 128) {
        links = runSearch<2>(nodes, options);
    } else if (nodes <= 192) {
        links = runSearch<3>(nodes, options);
    } else {
        links = runSearch<4>(nodes, options);
    }
    Graph graph(nodes);
    for (auto [a, b] : links) graph.addEdge(a, b);
    return graph;
}

}  // namespace fracvol::topology
