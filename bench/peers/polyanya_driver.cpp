// Times Polyanya (built from a checkout the user names; none of its code is in this repository)
// on point-to-point queries, for bench/bench_point_to_point.py.
//
// Usage: polyanya_driver MESH REPEAT < queries   (one "sx sy gx gy" per line)
// Prints one "length microseconds" line per query: the length Polyanya returns (-1 when it
// finds no path) and the best of REPEAT timed searches.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "mesh.h"
#include "point.h"
#include "searchinstance.h"

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: %s MESH REPEAT < queries\n", argv[0]);
        return 2;
    }
    std::ifstream in(argv[1]);
    polyanya::Mesh mesh(in);
    polyanya::SearchInstance search(&mesh);
    const int repeat = std::atoi(argv[2]);
    double sx, sy, gx, gy;
    while (std::cin >> sx >> sy >> gx >> gy) {
        double best = 1e300, cost = -1;
        for (int k = 0; k < repeat; ++k) {
            auto t0 = std::chrono::steady_clock::now();
            search.set_start_goal({sx, sy}, {gx, gy});
            const bool found = search.search();
            auto t1 = std::chrono::steady_clock::now();
            cost = found ? search.get_cost() : -1;
            best = std::min(best, std::chrono::duration<double, std::micro>(t1 - t0).count());
        }
        std::printf("%.17g %.3f\n", cost, best);
    }
    return 0;
}
