#pragma once
// The image cut into tiles, in the order they are handed out. Tiles are the
// unit of progress today and of distribution over nodes later.
#include <algorithm>
#include <vector>

namespace fracvol {

struct Tile {
    int x = 0, y = 0, width = 0, height = 0;
};

inline std::vector<Tile> cutIntoTiles(int width, int height, int tile_size) {
    std::vector<Tile> tiles;
    for (int y = 0; y < height; y += tile_size)
        for (int x = 0; x < width; x += tile_size)
            tiles.push_back({x, y, std::min(tile_size, width - x), std::min(tile_size, height - y)});
    return tiles;
}

}  // namespace fracvol
