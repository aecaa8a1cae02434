//! The page's files, compiled into the executable so the view works offline and `cargo
//! build` needs no npm (the three.js bundle is committed; `web/build-three.sh` rebuilds it).

/// A file the server answers with.
pub struct Asset {
    pub path: &'static str,
    pub content_type: &'static str,
    pub body: &'static [u8],
}

const JS: &str = "text/javascript; charset=utf-8";

/// Every file of the page; `/` is `index.html`.
pub const ASSETS: &[Asset] = &[
    Asset {
        path: "/index.html",
        content_type: "text/html; charset=utf-8",
        body: include_bytes!("../web/index.html"),
    },
    Asset {
        path: "/view.js",
        content_type: JS,
        body: include_bytes!("../web/view.js"),
    },
    Asset {
        path: "/ned.js",
        content_type: JS,
        body: include_bytes!("../web/ned.js"),
    },
    Asset {
        path: "/vehicle.js",
        content_type: JS,
        body: include_bytes!("../web/vehicle.js"),
    },
    Asset {
        path: "/plots.js",
        content_type: JS,
        body: include_bytes!("../web/plots.js"),
    },
    Asset {
        path: "/three.bundle.js",
        content_type: JS,
        body: include_bytes!("../web/three.bundle.js"),
    },
    Asset {
        path: "/three-LICENSE",
        content_type: "text/plain; charset=utf-8",
        body: include_bytes!("../web/three-LICENSE"),
    },
];

/// The asset at `path` (`/` is the page itself).
pub fn asset(path: &str) -> Option<&'static Asset> {
    let path = if path == "/" { "/index.html" } else { path };
    ASSETS.iter().find(|a| a.path == path)
}
