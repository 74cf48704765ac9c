// `segfilld run SCENE.json --out DIR`: one scene through the runner, here.
#pragma once

namespace segfill::server {

int RunMain(int argc, char** argv);

}  // namespace segfill::server
