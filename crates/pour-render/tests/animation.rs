//! Animations and figures: GIF frames, contact-sheet panels.

use pour_render::{ContactSheet, GifWriter, Image, contact_sheet_frames};

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("pour-render-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn gif_has_one_image_per_frame_and_loops() {
    let dir = temp_dir("gif");
    let path = dir.join("pour.gif");
    let mut gif = GifWriter::create(&path, 64, 48, 12.5).unwrap();
    for i in 0..7u8 {
        let mut img = Image::new(128, 96, [240, 240, 240]);
        img.fill_rect(i as i64 * 10, 20, 30, 30, [200, 20 * i, 30]);
        gif.add(&img).unwrap();
    }
    assert_eq!(gif.frame_count(), 7);
    gif.finish().unwrap();
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::fs::File::open(&path).unwrap())
        .unwrap();
    assert_eq!((decoder.width(), decoder.height()), (64, 48));
    let mut frames = 0;
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!(frame.delay, 8);
        frames += 1;
    }
    assert_eq!(frames, 7);
    assert_eq!(decoder.repeat(), gif::Repeat::Infinite);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn contact_sheet_has_six_labelled_panels() {
    let dir = temp_dir("sheet");
    let (pw, ph) = (80, 60);
    let mut sheet = ContactSheet::new(pw, ph);
    let frames = contact_sheet_frames(50, 6);
    for (k, &f) in frames.iter().enumerate() {
        let img = Image::new(160, 120, [40 * k as u8, 90, 200]);
        sheet
            .add(&img, &format!("t = {:.2} s", f as f32 * 0.02))
            .unwrap();
    }
    assert_eq!(sheet.panels_filled(), 6);
    let img = sheet.image();
    // Six coloured runs across the panels' middle row, separated by white margins.
    let y = ph / 2 + 8;
    let mut runs = 0;
    let mut inside = false;
    for x in 0..img.width {
        let coloured = img.pixel(x, y) != [255; 3];
        if coloured && !inside {
            runs += 1;
        }
        inside = coloured;
    }
    assert_eq!(runs, 6);
    // Each panel has dark label text below it.
    for k in 0..6 {
        let (x0, y0) = sheet.panel_origin(k);
        let ink = (y0 + ph..img.height)
            .flat_map(|y| (x0..x0 + pw).map(move |x| (x, y)))
            .filter(|&(x, y)| img.pixel(x, y)[0] < 80)
            .count();
        assert!(ink > 30, "panel {k}: {ink}");
    }
    let path = dir.join("contact_sheet.png");
    sheet.write(&path).unwrap();
    assert!(path.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
