// The report page's style, body and script (page_template.cpp); page.cpp
// assembles them.
#pragma once

namespace texture::report {

const char* page_style();
const char* page_body();
const char* page_script();

}  // namespace texture::report
