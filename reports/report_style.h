#pragma once
// The reports' stylesheet, inlined into each page so that it is one
// self-contained file. Print rules keep figures and table rows whole and
// drop the navigation.

namespace ejectid::reports {

inline constexpr char kReportCss[] = R"css(
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; color: #1a1a1a;
       max-width: 1140px; margin: 0 auto; padding: 0 16px 32px; line-height: 1.4; }
nav { position: sticky; top: 0; background: #ffffffee; padding: 6px 0;
      border-bottom: 1px solid #ddd; font-size: 14px; }
nav a { margin-right: 14px; color: #2166ac; text-decoration: none; }
h1 { font-size: 26px; margin: 18px 0 6px; }
h2 { font-size: 21px; border-bottom: 2px solid #2166ac; padding-bottom: 3px; margin-top: 30px; }
h3 { font-size: 17px; margin: 20px 0 6px; }
h4 { margin: 8px 0 4px; }
.verdict { font-size: 19px; font-weight: bold; background: #eef4fa; border-left: 6px solid #2166ac;
           padding: 10px 14px; margin: 10px 0 14px; }
table { border-collapse: collapse; margin: 6px 0 10px; font-size: 14px; }
th, td { border: 1px solid #cfcfcf; padding: 3px 8px; text-align: left; vertical-align: top; }
th { background: #f2f2f2; }
table.facts th { width: 170px; }
td.num, table.num td { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
table.num td.text { text-align: left; }
tr.undetermined td { background: #fff4e0; }
.na { color: #8a5a00; font-style: italic; }
.note { color: #555; font-size: 13px; }
figure { margin: 12px 0 18px; }
figure.plot img { width: 100%; height: auto; display: block; border: 1px solid #e4e4e4; }
figcaption { font-size: 13px; color: #444; margin-top: 4px; }
.frames { display: flex; flex-wrap: wrap; gap: 10px; }
figure.frame { margin: 0; flex: 1 1 340px; max-width: 49%; }
figure.frame img { width: 100%; height: auto; border: 1px solid #ccc; }
.badge { padding: 1px 7px; border-radius: 8px; font-size: 13px; white-space: nowrap; }
.badge.added { background: #d9f0d3; color: #00441b; }
.badge.rejected { background: #f4cccc; color: #67000d; }
.badge.neutral { background: #e8e8e8; color: #333; }
.effect { border-left: 4px solid #1b7837; padding-left: 10px; margin: 8px 0; }
.fallback { background: #fff4e0; padding: 8px; }
.signoff { display: flex; gap: 40px; margin-top: 40px; font-size: 14px; }
.signoff .line { display: inline-block; width: 170px; border-bottom: 1px solid #333; }
@media print {
  @page { size: A4; margin: 14mm; }
  body { max-width: none; padding: 0; font-size: 10pt; }
  nav { display: none; }
  h2 { break-after: avoid; }
  figure, tr, .effect, .verdict { break-inside: avoid; }
  /* A4 is narrower than the screen layout: let wide tables wrap. */
  table { font-size: 8pt; }
  td.num, table.num td { white-space: normal; }
  th, td { padding: 2px 4px; }
  figure.plot img { border: none; }
  a { color: inherit; text-decoration: none; }
}
)css";

}  // namespace ejectid::reports
