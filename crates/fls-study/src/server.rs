//! The study web app: the participant pages, their JSON API and the admin pages (axum).
//!
//! Routes (all assets are embedded; the pages load nothing from outside the server):
//!
//! | route | what |
//! | --- | --- |
//! | `GET /` | the participant page (consent → one screen per letter → thank you) |
//! | `GET /api/study` | the current study's texts |
//! | `POST /api/participants` | 201 `{id, sequence, position}`, the design's next sequence |
//! | `GET /api/participants/{id}` | `{id, sequence, position, done}` |
//! | `POST /api/participants/{id}/presentations` | `{position}` → the stimulus to show; records when it was first shown |
//! | `POST /api/participants/{id}/responses` | `{letter, position, answer, confidence, duration_ms}` → 201 once committed |
//! | `GET /api/assets/{id}` | an uploaded video |
//! | `GET /admin`, `GET /admin/analysis` | admin pages (token) |
//! | `POST /admin/login`, `POST /admin/logout` | sets / clears the admin cookie |
//! | `GET /api/admin/responses.csv` (cells that would start a spreadsheet formula get a leading `'`: [`analysis::neutralise_cell`]), `/api/admin/responses.json` (the same rows raw: `{"format": "fls-study-responses", "version": 1, "responses": [...]}`), `/api/admin/participants.csv` (sequence and how it was assigned), `/api/admin/progress`, `/api/admin/analysis.json`, `/api/admin/boxplot.svg`, `GET`/`POST /api/admin/studies`, `POST /api/admin/assets` | admin API (token) |
//!
//! Admin routes accept `Authorization: Bearer TOKEN` or the cookie `/admin/login` sets, and answer
//! 401 otherwise. Refused input gets a 4xx status and `{"error": "..."}`.

use std::collections::{BTreeMap, HashMap};
use std::net::SocketAddr;
use std::path::Path;
use std::sync::{Arc, Mutex};

use axum::body::Bytes;
use axum::extract::{Path as UrlPath, Query, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{Html, IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use axum::{Form, Json, Router};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::analysis::{self, Acceptance};
use crate::config::StudyConfig;
use crate::design;
use crate::legibility::{MachineReading, ReadingCache};
use crate::report_html::html_escape;
use crate::stimulus;
use crate::store::{NewResponse, Refusal, Store, StudySelection};
use crate::StudyError;

mod admin_worker;
mod writer;
use admin_worker::AdminWorker;
use writer::{WriteError, Writer};

const INDEX_HTML: &str = include_str!("../assets/web/index.html");
const STUDY_JS: &str = include_str!("../assets/web/study.js");
const STUDY_CSS: &str = include_str!("../assets/web/study.css");
const ADMIN_HTML: &str = include_str!("../assets/web/admin.html");
const ADMIN_JS: &str = include_str!("../assets/web/admin.js");
const LOGIN_HTML: &str = include_str!("../assets/web/login.html");

/// The name of the admin cookie.
const ADMIN_COOKIE: &str = "fls_admin";

/// The largest request body accepted (video uploads go up to this), bytes.
const MAX_BODY_BYTES: usize = 256 * 1024 * 1024;

/// (study, letter, condition) → what the page is sent for that letter: the members
/// `"question":…,"stimulus":…,"trail_s":…` of the JSON object, serialized once (a flight's light
/// path is tens of kB of numbers: formatting them on every presentation cost more CPU than the rest
/// of the request).
type PageCache = HashMap<(i64, String, Option<String>), Arc<str>>;

#[derive(Clone)]
struct AppState {
    /// The participants' connection, on its own thread: every write, and the reads of the answer
    /// path, committed in batches ([`writer`]).
    writer: Arc<Writer>,
    /// A second connection to the same database for the reads that take long: the admin exports,
    /// progress and analysis, and videos. The database is in WAL mode, so these reads neither wait
    /// for the participants' commits nor hold them up (on one connection an export of every
    /// response held the lock that every answer waits for).
    reader: Arc<Mutex<Store>>,
    admin_token: Arc<str>,
    /// (study, letter, condition) → what the page is sent; studies never change, so this is
    /// compiled and serialized once.
    pages: Arc<Mutex<PageCache>>,
    /// Where the admin routes compute (statistics, figures, and the machine's reading of each
    /// stimulus, kept in the worker's [`ReadingCache`]: read once per stimulus).
    admin_worker: Arc<AdminWorker>,
}

/// An error answer: status and message, sent as `{"error": message}`.
struct ApiError(StatusCode, String);

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.0, Json(json!({ "error": self.1 }))).into_response()
    }
}

impl From<StudyError> for ApiError {
    fn from(e: StudyError) -> Self {
        if e.is_bad_input() {
            ApiError(StatusCode::UNPROCESSABLE_ENTITY, e.to_string())
        } else {
            ApiError(StatusCode::INTERNAL_SERVER_ERROR, e.to_string())
        }
    }
}

impl From<Refusal> for ApiError {
    fn from(r: Refusal) -> Self {
        let status = match r {
            Refusal::UnknownParticipant(_) => StatusCode::NOT_FOUND,
            Refusal::Conflict(_) => StatusCode::CONFLICT,
            Refusal::Invalid(_) => StatusCode::UNPROCESSABLE_ENTITY,
        };
        ApiError(status, r.message().to_string())
    }
}

type ApiResult<T> = Result<T, ApiError>;

/// Runs `f` on the participants' connection in the writer's next batch; returns once that batch
/// is committed.
async fn with_store<T: Send + 'static>(
    st: &AppState,
    f: impl FnOnce(&mut Store) -> Result<T, StudyError> + Send + 'static,
) -> ApiResult<T> {
    st.writer.run(f).await.map_err(|e| match e {
        WriteError::Work(e) => ApiError::from(e),
        WriteError::Commit(why) => ApiError(StatusCode::INTERNAL_SERVER_ERROR, format!("not stored: {why}")),
        WriteError::Lost => {
            ApiError(StatusCode::INTERNAL_SERVER_ERROR, "not stored: the request did not complete".into())
        }
    })
}

/// Runs `f` on the reading connection ([`AppState::reader`]) on a blocking thread.
async fn with_reader<T: Send + 'static>(
    st: &AppState,
    f: impl FnOnce(&mut Store) -> Result<T, StudyError> + Send + 'static,
) -> ApiResult<T> {
    let store = Arc::clone(&st.reader);
    tokio::task::spawn_blocking(move || {
        let mut guard = store
            .lock()
            .map_err(|_| ApiError(StatusCode::INTERNAL_SERVER_ERROR, "store lock poisoned".into()))?;
        f(&mut guard).map_err(ApiError::from)
    })
    .await
    .map_err(|e| ApiError(StatusCode::INTERNAL_SERVER_ERROR, format!("worker failed: {e}")))?
}

fn parse_json<T: serde::de::DeserializeOwned>(body: &Bytes) -> ApiResult<T> {
    serde_json::from_slice(body).map_err(|e| ApiError(StatusCode::BAD_REQUEST, format!("request body: {e}")))
}

impl AppState {
    fn new(mut store: Store, admin_token: &str) -> Result<Self, StudyError> {
        let pages = current_pages(&mut store)?;
        Ok(AppState {
            reader: Arc::new(Mutex::new(store.reopen()?)),
            writer: Arc::new(Writer::start(store)?),
            admin_token: Arc::from(admin_token),
            pages: Arc::new(Mutex::new(pages)),
            admin_worker: Arc::new(AdminWorker::start(Arc::default())?),
        })
    }
}

/// Builds the app on an open store (and a second connection to its database for the admin
/// routes' reads). `admin_token` guards every admin route.
///
/// # Errors
/// The store's, opening the second connection.
pub fn router(store: Store, admin_token: &str) -> Result<Router, StudyError> {
    let state = AppState::new(store, admin_token)?;
    Ok(Router::new()
        .route("/", get(|| async { Html(INDEX_HTML) }))
        .route(
            "/static/study.js",
            get(|| async { ([(header::CONTENT_TYPE, "text/javascript; charset=utf-8")], STUDY_JS) }),
        )
        .route(
            "/static/study.css",
            get(|| async { ([(header::CONTENT_TYPE, "text/css; charset=utf-8")], STUDY_CSS) }),
        )
        .route(
            "/static/admin.js",
            get(|| async { ([(header::CONTENT_TYPE, "text/javascript; charset=utf-8")], ADMIN_JS) }),
        )
        .route("/api/study", get(study_info))
        .route("/api/participants", post(create_participant))
        .route("/api/participants/:id", get(get_participant))
        .route("/api/participants/:id/presentations", post(present))
        .route("/api/participants/:id/responses", post(respond))
        .route("/api/assets/:id", get(get_asset))
        .route("/admin", get(admin_page))
        .route("/admin/login", post(admin_login))
        .route("/admin/logout", post(admin_logout))
        .route("/admin/analysis", get(admin_analysis_page))
        .route("/api/admin/responses.csv", get(admin_csv))
        .route("/api/admin/responses.json", get(admin_responses_json))
        .route("/api/admin/progress", get(admin_progress))
        .route("/api/admin/participants.csv", get(admin_participants_csv))
        .route("/api/admin/analysis.json", get(admin_analysis_json))
        .route("/api/admin/boxplot.svg", get(admin_boxplot))
        .route("/api/admin/studies", get(admin_studies).post(admin_create_study))
        .route("/api/admin/assets", post(admin_upload_asset))
        .fallback(|| async { ApiError(StatusCode::NOT_FOUND, "no such page".into()) })
        .layer(axum::extract::DefaultBodyLimit::max(MAX_BODY_BYTES))
        .layer(axum::middleware::from_fn(security_headers))
        .with_state(state))
}

/// Pages may load only from this server (Content-Security-Policy), and nothing is cached.
async fn security_headers(req: axum::extract::Request, next: axum::middleware::Next) -> Response {
    let mut res = next.run(req).await;
    let h = res.headers_mut();
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(
            "default-src 'self'; img-src 'self' data:; media-src 'self'; style-src 'self' 'unsafe-inline'; \
             connect-src 'self'; frame-ancestors 'none'",
        ),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    h.insert(header::REFERRER_POLICY, HeaderValue::from_static("no-referrer"));
    res
}

/// Opens `db`, binds `listen` and serves until the process ends. Blocking; builds its own runtime.
/// `on_ready` is called with the bound address once the server accepts connections.
pub fn serve(
    db: &Path,
    listen: SocketAddr,
    admin_token: &str,
    on_ready: impl FnOnce(SocketAddr),
) -> Result<(), StudyError> {
    let store = Store::open(db)?;
    let app = router(store, admin_token)?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| StudyError::Server { message: "starting the runtime".into(), source: e })?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(listen)
            .await
            .map_err(|e| StudyError::Server { message: format!("binding {listen}"), source: e })?;
        let addr = listener
            .local_addr()
            .map_err(|e| StudyError::Server { message: "reading the bound address".into(), source: e })?;
        on_ready(addr);
        axum::serve(listener, app)
            .await
            .map_err(|e| StudyError::Server { message: "serving".into(), source: e })
    })
}

async fn study_info(State(st): State<AppState>) -> ApiResult<Json<serde_json::Value>> {
    let (id, c) = with_store(&st, |s| s.current_study()).await?;
    Ok(Json(json!({
        "study_id": id, "name": c.name, "consent_text": c.consent_text, "question": c.question,
        "letters_per_participant": c.letters.len(), "trail_s": c.trail_s,
    })))
}

async fn create_participant(State(st): State<AppState>) -> ApiResult<(StatusCode, Json<serde_json::Value>)> {
    let p = with_store(&st, |s| s.create_participant()).await?;
    Ok((StatusCode::CREATED, Json(json!({ "id": p.id, "sequence": p.sequence, "position": p.position }))))
}

async fn get_participant(
    State(st): State<AppState>,
    UrlPath(id): UrlPath<String>,
) -> ApiResult<Json<serde_json::Value>> {
    let key = id.clone();
    match with_store(&st, move |s| s.participant(&key)).await? {
        Some(p) => {
            Ok(Json(json!({ "id": p.id, "sequence": p.sequence, "position": p.position, "done": p.done })))
        }
        None => Err(Refusal::UnknownParticipant(format!("no participant with id {id:?}")).into()),
    }
}

#[derive(Deserialize)]
struct PresentBody {
    position: i64,
}

async fn present(
    State(st): State<AppState>,
    UrlPath(id): UrlPath<String>,
    body: Bytes,
) -> ApiResult<Response> {
    let b: PresentBody = parse_json(&body)?;
    let (p, letter) = with_store(&st, move |s| s.record_presentation(&id, b.position)).await??;
    let condition = p.condition_at(p.position).map(String::from);
    let key = (p.study_id, letter.clone(), condition.clone());
    let cached = st.pages.lock().ok().and_then(|m| m.get(&key).cloned());
    let page = match cached {
        Some(page) => page,
        None => {
            let study_id = p.study_id;
            let config = with_store(&st, move |s| s.study_shared(study_id)).await?;
            let page: Arc<str> = page_members(&config, &letter, condition.as_deref())
                .map_err(|m| ApiError(StatusCode::INTERNAL_SERVER_ERROR, m))?
                .into();
            if let Ok(mut m) = st.pages.lock() {
                m.insert(key, Arc::clone(&page));
            }
            page
        }
    };
    let place = json!({
        "position": p.position, "letter": p.sequence.chars().nth(p.position).map(String::from),
        "total": p.sequence.chars().count(),
    });
    let body = format!("{{{},{page}}}", json_members(&place));
    Ok(([(header::CONTENT_TYPE, "application/json")], body).into_response())
}

/// What the page is sent for `letter` (in `condition`) of the study `config`, as JSON object members
/// ([`PageCache`]).
fn page_members(config: &StudyConfig, letter: &str, condition: Option<&str>) -> Result<String, String> {
    let stim =
        config.stimulus_for(letter, condition).ok_or_else(|| format!("no stimulus for letter {letter}"))?;
    let compiled = stimulus::compile(&stim)?;
    Ok(json_members(&json!({ "question": config.question, "trail_s": config.trail_s, "stimulus": compiled })))
}

/// The pages of the current study, compiled before the server listens: after a restart every
/// participant asks for a letter at once, and each of those requests compiled the same stimulus
/// (a few ms of CPU each) on the async threads before the first had filled the cache. A stimulus
/// that does not compile is left out (its presentation reports why).
fn current_pages(store: &mut Store) -> Result<PageCache, StudyError> {
    let (id, _) = store.current_study()?;
    let config = store.study_shared(id)?;
    let conditions: Vec<Option<&str>> = if config.conditions.is_empty() {
        vec![None]
    } else {
        config.conditions.iter().map(|c| Some(c.as_str())).collect()
    };
    let mut pages = PageCache::new();
    for letter in &config.letters {
        for &c in &conditions {
            if let Ok(page) = page_members(&config, letter, c) {
                pages.insert((id, letter.clone(), c.map(String::from)), page.into());
            }
        }
    }
    Ok(pages)
}

/// The members of a JSON object as text, without the braces (`"a":1,"b":2`), to join objects.
fn json_members(object: &serde_json::Value) -> String {
    let text = object.to_string();
    text.strip_prefix('{').and_then(|t| t.strip_suffix('}')).unwrap_or_default().to_string()
}

async fn respond(
    State(st): State<AppState>,
    UrlPath(id): UrlPath<String>,
    body: Bytes,
) -> ApiResult<(StatusCode, Json<serde_json::Value>)> {
    let r: NewResponse = parse_json(&body)?;
    let p = with_store(&st, move |s| s.add_response(&id, &r)).await??;
    Ok((
        StatusCode::CREATED,
        Json(json!({ "id": p.id, "sequence": p.sequence, "position": p.position, "done": p.done })),
    ))
}

async fn get_asset(State(st): State<AppState>, UrlPath(id): UrlPath<i64>) -> ApiResult<Response> {
    match with_reader(&st, move |s| s.asset(id)).await? {
        Some((mime, data)) => Ok(([(header::CONTENT_TYPE, mime)], data).into_response()),
        None => Err(ApiError(StatusCode::NOT_FOUND, format!("no asset {id}"))),
    }
}

/// Compares in time independent of where the strings differ.
fn same_token(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

fn is_admin(st: &AppState, headers: &HeaderMap) -> bool {
    if st.admin_token.is_empty() {
        return false;
    }
    let bearer = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "))
        .map(str::trim);
    if bearer.is_some_and(|t| same_token(t, &st.admin_token)) {
        return true;
    }
    headers
        .get_all(header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .filter_map(|kv| kv.trim().strip_prefix(ADMIN_COOKIE).and_then(|r| r.strip_prefix('=')))
        .any(|t| same_token(t, &st.admin_token))
}

fn require_admin(st: &AppState, headers: &HeaderMap) -> ApiResult<()> {
    if is_admin(st, headers) {
        Ok(())
    } else {
        Err(ApiError(StatusCode::UNAUTHORIZED, "admin token required (Authorization: Bearer TOKEN)".into()))
    }
}

fn login_page(message: &str) -> Response {
    let html = LOGIN_HTML.replace("{{message}}", &html_escape(message));
    (StatusCode::UNAUTHORIZED, [(header::WWW_AUTHENTICATE, "Bearer")], Html(html)).into_response()
}

async fn admin_page(State(st): State<AppState>, headers: HeaderMap) -> Response {
    if is_admin(&st, &headers) {
        Html(ADMIN_HTML).into_response()
    } else {
        login_page("")
    }
}

#[derive(Deserialize)]
struct LoginForm {
    token: String,
}

async fn admin_login(State(st): State<AppState>, Form(f): Form<LoginForm>) -> Response {
    if !st.admin_token.is_empty() && same_token(f.token.trim(), &st.admin_token) {
        let cookie = format!("{ADMIN_COOKIE}={}; HttpOnly; SameSite=Strict; Path=/", st.admin_token);
        ([(header::SET_COOKIE, cookie)], Redirect::to("/admin")).into_response()
    } else {
        login_page("That token is not right.")
    }
}

async fn admin_logout() -> Response {
    let cookie = format!("{ADMIN_COOKIE}=; HttpOnly; SameSite=Strict; Path=/; Max-Age=0");
    ([(header::SET_COOKIE, cookie)], Redirect::to("/admin")).into_response()
}

async fn admin_csv(State(st): State<AppState>, headers: HeaderMap) -> ApiResult<Response> {
    require_admin(&st, &headers)?;
    let rows = with_reader(&st, |s| s.responses(None)).await?;
    let mut buf = Vec::new();
    analysis::write_csv(&rows, &mut buf)
        .map_err(|e| ApiError(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?;
    Ok((
        [
            (header::CONTENT_TYPE, "text/csv; charset=utf-8"),
            (header::CONTENT_DISPOSITION, "attachment; filename=\"responses.csv\""),
        ],
        buf,
    )
        .into_response())
}

/// The raw responses as JSON, exactly as stored (no cell neutralised: that is the CSV's concern).
#[derive(Serialize)]
struct ResponsesJson {
    format: &'static str,
    version: u32,
    responses: Vec<analysis::ResponseRow>,
}

async fn admin_responses_json(
    State(st): State<AppState>,
    headers: HeaderMap,
) -> ApiResult<Json<ResponsesJson>> {
    require_admin(&st, &headers)?;
    let responses = with_reader(&st, |s| s.responses(None)).await?;
    Ok(Json(ResponsesJson { format: "fls-study-responses", version: 1, responses }))
}

async fn admin_participants_csv(State(st): State<AppState>, headers: HeaderMap) -> ApiResult<Response> {
    require_admin(&st, &headers)?;
    let rows = with_reader(&st, |s| s.participants()).await?;
    let mut w = csv::Writer::from_writer(Vec::new());
    let header = ["participant_id", "study_id", "arrival", "sequence", "assignment", "created_ms", "answers"];
    let internal = |e: csv::Error| ApiError(StatusCode::INTERNAL_SERVER_ERROR, e.to_string());
    w.write_record(header).map_err(internal)?;
    for p in rows {
        let record = [
            p.id,
            p.study_id.to_string(),
            p.arrival.to_string(),
            p.sequence,
            p.assignment,
            p.created_ms.to_string(),
            p.answers.to_string(),
        ];
        w.write_record(record.iter().map(|cell| analysis::neutralise_cell(cell).into_owned()))
            .map_err(internal)?;
    }
    let buf = w.into_inner().map_err(|e| ApiError(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?;
    Ok(([(header::CONTENT_TYPE, "text/csv; charset=utf-8")], buf).into_response())
}

async fn admin_progress(
    State(st): State<AppState>,
    headers: HeaderMap,
) -> ApiResult<Json<serde_json::Value>> {
    require_admin(&st, &headers)?;
    let (p, config) = with_reader(&st, |s| Ok((s.progress()?, s.current_study()?.1))).await?;
    Ok(Json(json!({ "progress": p, "config": config })))
}

/// Query options of the analysis routes: which responses and which acceptance rules.
#[derive(Deserialize, Default)]
struct AnalysisQuery {
    /// Only this study (default: the current one; `all` for every study).
    study: Option<String>,
    /// Override: count "8" as S.
    eight_as_s: Option<bool>,
}

/// What the analysis routes read: the rows, the rules, the title, and the configuration with its
/// study's id.
struct Loaded {
    rows: Vec<analysis::ResponseRow>,
    acceptance: Acceptance,
    title: String,
    config: StudyConfig,
    config_study_id: i64,
}

async fn load_analysis(st: &AppState, q: AnalysisQuery) -> ApiResult<Loaded> {
    with_reader(st, move |s| {
        let input = s.analysis_input(StudySelection::parse(q.study.as_deref())?)?;
        let mut acceptance = input.acceptance;
        if let Some(e) = q.eight_as_s {
            acceptance.eight_as_s = e;
        }
        Ok(Loaded {
            rows: input.rows,
            acceptance,
            title: input.title,
            config: input.config,
            config_study_id: input.config_study_id,
        })
    })
    .await
}

/// The analysis as JSON: the report's keys, plus `legibility` (letter → the machine's reading of
/// its stimulus, or null for a video).
#[derive(Serialize)]
struct AnalysisJson {
    #[serde(flatten)]
    report: analysis::Report,
    legibility: BTreeMap<String, Option<MachineReading>>,
}

/// Runs the admin routes' computing on the admin thread ([`admin_worker`]: one job at a time, at a
/// lower CPU priority than the participants' requests).
async fn admin_work<T: Send + 'static>(
    st: &AppState,
    f: impl FnOnce(&ReadingCache) -> ApiResult<T> + Send + 'static,
) -> ApiResult<T> {
    st.admin_worker.run(f).await.unwrap_or_else(|| {
        Err(ApiError(StatusCode::INTERNAL_SERVER_ERROR, "the admin computation failed".into()))
    })
}

/// The machine's readings of the study's stimuli, from the server's [`ReadingCache`] (the first
/// request of a study draws and reads its stimuli).
fn machine_readings(cache: &ReadingCache, l: &Loaded) -> ApiResult<BTreeMap<String, Option<MachineReading>>> {
    cache
        .readings(l.config_study_id, &l.config)
        .map_err(|e| ApiError(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))
}

async fn admin_analysis_json(
    State(st): State<AppState>,
    headers: HeaderMap,
    Query(q): Query<AnalysisQuery>,
) -> ApiResult<Json<AnalysisJson>> {
    require_admin(&st, &headers)?;
    let l = load_analysis(&st, q).await?;
    let a = admin_work(&st, move |cache| {
        let legibility = machine_readings(cache, &l)?;
        Ok(AnalysisJson { report: analysis::analyze(&l.rows, &l.acceptance), legibility })
    })
    .await?;
    Ok(Json(a))
}

async fn admin_boxplot(
    State(st): State<AppState>,
    headers: HeaderMap,
    Query(q): Query<AnalysisQuery>,
) -> ApiResult<Response> {
    require_admin(&st, &headers)?;
    let l = load_analysis(&st, q).await?;
    let svg = admin_work(&st, move |_| {
        Ok(analysis::boxplot_svg(
            &analysis::correct_durations_by_sequence(&l.rows, &l.acceptance),
            "Duration of correct answers by sequence",
        ))
    })
    .await?;
    Ok(([(header::CONTENT_TYPE, "image/svg+xml")], svg).into_response())
}

async fn admin_analysis_page(
    State(st): State<AppState>,
    headers: HeaderMap,
    Query(q): Query<AnalysisQuery>,
) -> Response {
    if !is_admin(&st, &headers) {
        return login_page("");
    }
    let l = match load_analysis(&st, q).await {
        Ok(v) => v,
        Err(e) => return e.into_response(),
    };
    let page = admin_work(&st, move |cache| {
        let machine = machine_readings(cache, &l)?;
        let report = analysis::analyze(&l.rows, &l.acceptance);
        Ok(crate::report_html::render(&report, &l.rows, &l.acceptance, &l.title, &machine))
    })
    .await;
    match page {
        Ok(html) => Html(html).into_response(),
        Err(e) => e.into_response(),
    }
}

async fn admin_studies(State(st): State<AppState>, headers: HeaderMap) -> ApiResult<Json<serde_json::Value>> {
    require_admin(&st, &headers)?;
    let list = with_reader(&st, |s| s.studies()).await?;
    let list: Vec<_> = list
        .into_iter()
        .map(|(id, name, created_ms)| json!({"id": id, "name": name, "created_ms": created_ms}))
        .collect();
    Ok(Json(json!({ "studies": list })))
}

/// A new study: a [`StudyConfig`], plus optionally `design` (`cyclic` or `williams`) to build the
/// sequences from the letters.
#[derive(Deserialize)]
struct CreateStudy {
    #[serde(flatten)]
    config: StudyConfig,
    design: Option<String>,
}

async fn admin_create_study(
    State(st): State<AppState>,
    headers: HeaderMap,
    body: Bytes,
) -> ApiResult<(StatusCode, Json<serde_json::Value>)> {
    require_admin(&st, &headers)?;
    let CreateStudy { mut config, design: d } = parse_json(&body)?;
    if let Some(d) = d {
        let letters: Vec<char> = config.letters.iter().filter_map(|l| l.chars().next()).collect();
        config.sequences = match d.as_str() {
            "cyclic" => design::cyclic_latin_square(&letters)?,
            "williams" => design::williams_design(&letters)?,
            other => {
                return Err(ApiError(
                    StatusCode::UNPROCESSABLE_ENTITY,
                    format!("design: {other:?} is not cyclic or williams"),
                ))
            }
        };
    }
    let (id, config) = with_store(&st, move |s| {
        let id = s.create_study(&config)?;
        Ok((id, config))
    })
    .await?;
    Ok((StatusCode::CREATED, Json(json!({ "id": id, "config": config }))))
}

#[derive(Deserialize)]
struct AssetQuery {
    name: Option<String>,
}

async fn admin_upload_asset(
    State(st): State<AppState>,
    headers: HeaderMap,
    Query(q): Query<AssetQuery>,
    body: Bytes,
) -> ApiResult<(StatusCode, Json<serde_json::Value>)> {
    require_admin(&st, &headers)?;
    let mime = headers.get(header::CONTENT_TYPE).and_then(|v| v.to_str().ok()).unwrap_or("").to_string();
    if !matches!(mime.as_str(), "video/mp4" | "video/webm" | "video/ogg") {
        return Err(ApiError(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            format!("Content-Type {mime:?}: upload video/mp4, video/webm or video/ogg"),
        ));
    }
    if body.is_empty() {
        return Err(ApiError(StatusCode::UNPROCESSABLE_ENTITY, "empty upload".into()));
    }
    let name = q.name.unwrap_or_else(|| "video".into());
    let id = with_store(&st, move |s| s.add_asset(&name, &mime, &body)).await?;
    Ok((StatusCode::CREATED, Json(json!({ "id": id, "stimulus": {"kind": "video", "asset_id": id} }))))
}

/// A fresh random admin token (128 bits from the thread's OS-seeded generator, hex).
pub fn random_token() -> String {
    format!("{:032x}", rand::random::<u128>())
}

/// The admin token to serve with: the one given (`--admin-token`), or a fresh [`random_token`];
/// the flag says whether it was made here (the caller shows it, or nobody could log in).
///
/// # Errors
/// [`StudyError::Input`] for a blank token.
pub fn admin_token(given: Option<String>) -> Result<(String, bool), StudyError> {
    match given {
        Some(t) if t.trim().is_empty() => Err(StudyError::Input { message: "--admin-token: empty".into() }),
        Some(t) => Ok((t, false)),
        None => Ok((random_token(), true)),
    }
}

/// Reads where to listen: `HOST:PORT`, or `tcp:HOST:PORT` as `fls fly --connect` writes it.
///
/// # Errors
/// [`StudyError::Input`] quoting the text.
pub fn parse_listen(text: &str) -> Result<SocketAddr, StudyError> {
    text.strip_prefix("tcp:").unwrap_or(text).parse().map_err(|_| StudyError::Input {
        message: format!("--listen: {text:?} is not HOST:PORT (or tcp:HOST:PORT)"),
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_blank_admin_token_is_refused_and_none_makes_one() {
        assert_eq!(admin_token(Some("s3cret".into())).unwrap(), ("s3cret".to_string(), false));
        assert_eq!(admin_token(Some("  ".into())).unwrap_err().to_string(), "--admin-token: empty");
        let (made, fresh) = admin_token(None).unwrap();
        assert!(fresh && made.len() == 32 && made.chars().all(|c| c.is_ascii_hexdigit()), "{made}");
        assert_ne!(made, admin_token(None).unwrap().0);
    }

    #[tokio::test]
    async fn the_analysis_pages_read_each_stimulus_once_not_on_every_refresh() {
        let dir = tempfile::tempdir().unwrap();
        let st = AppState::new(Store::open(&dir.path().join("s.db")).unwrap(), "t").unwrap();
        let headers = bearer("t");
        let letters = StudyConfig::paper().letters.len();
        for refresh in 0..3 {
            let Json(a) =
                admin_analysis_json(State(st.clone()), headers.clone(), Query(AnalysisQuery::default()))
                    .await
                    .map_err(|e| e.1)
                    .unwrap();
            assert_eq!(a.legibility.len(), letters, "refresh {refresh}");
            assert!(a.legibility.values().all(Option::is_some), "{:?}", a.legibility);
            let page =
                admin_analysis_page(State(st.clone()), headers.clone(), Query(AnalysisQuery::default()))
                    .await;
            assert_eq!(page.status(), StatusCode::OK);
            let work = st.admin_worker.run(|c| c.work()).await.unwrap();
            assert_eq!((work.recognizers_built, work.stimuli_read), (1, letters), "after refresh {refresh}");
        }
        // A new study's stimuli are read once more (the cache is by study and stimulus).
        let two = StudyConfig { name: "two".into(), ..StudyConfig::paper() };
        let id = with_store(&st, move |s| s.create_study(&two)).await.map_err(|e| e.1).unwrap();
        for q in [None, Some(id.to_string())] {
            let q = AnalysisQuery { study: q, eight_as_s: None };
            let Json(a) = admin_analysis_json(State(st.clone()), headers.clone(), Query(q))
                .await
                .map_err(|e| e.1)
                .unwrap();
            assert_eq!(a.legibility.len(), letters);
        }
        assert_eq!(st.admin_worker.run(|c| c.work()).await.unwrap().stimuli_read, 2 * letters);
    }

    #[tokio::test]
    async fn answers_commit_while_an_admin_read_holds_its_connection() {
        let dir = tempfile::tempdir().unwrap();
        let st = AppState::new(Store::open(&dir.path().join("s.db")).unwrap(), "t").unwrap();
        // An export in progress: the reading connection is taken until the answer is in.
        let (taken_tx, taken) = std::sync::mpsc::channel();
        let (done, done_rx) = std::sync::mpsc::channel::<()>();
        let reader = Arc::clone(&st.reader);
        let export = std::thread::spawn(move || {
            let _busy = reader.lock().unwrap();
            taken_tx.send(()).unwrap();
            done_rx.recv_timeout(std::time::Duration::from_secs(30)).ok();
        });
        taken.recv().unwrap();
        let answered = tokio::time::timeout(std::time::Duration::from_secs(10), async {
            let (_, Json(p)) = create_participant(State(st.clone())).await.map_err(|e| e.1).unwrap();
            let (id, letter) = (p["id"].as_str().unwrap().to_string(), &p["sequence"].as_str().unwrap()[..1]);
            let body =
                json!({"letter": letter, "position": 0, "answer": "=1+1", "confidence": 3, "duration_ms": 0});
            let (status, _) = respond(State(st.clone()), UrlPath(id), Bytes::from(body.to_string()))
                .await
                .map_err(|e| e.1)
                .unwrap();
            status
        })
        .await;
        done.send(()).unwrap();
        export.join().unwrap();
        assert_eq!(answered, Ok(StatusCode::CREATED), "the answer waited for the admin's connection");
        // And the reading connection sees it once free.
        let Json(all) = admin_responses_json(State(st.clone()), bearer("t")).await.map_err(|e| e.1).unwrap();
        assert_eq!(all.responses.iter().map(|r| r.answer.as_str()).collect::<Vec<_>>(), ["=1+1"]);
    }

    #[cfg(target_os = "linux")]
    #[tokio::test]
    async fn the_admin_computes_at_a_lower_priority_than_the_participants() {
        let dir = tempfile::tempdir().unwrap();
        let st = AppState::new(Store::open(&dir.path().join("s.db")).unwrap(), "t").unwrap();
        let ours = rustix::process::getpriority_process(None).unwrap();
        let admin = st.admin_worker.nice().await.unwrap();
        assert_eq!(admin, (ours + admin_worker::NICE_STEPS).min(19), "server at nice {ours}");
        assert!(admin > ours || ours == 19);
        // The participants' blocking threads keep the server's priority.
        let on_store = with_store(&st, |_| Ok(rustix::process::getpriority_process(None).unwrap())).await;
        assert_eq!(on_store.map_err(|e| e.1).unwrap(), ours);
        // A job that panics fails its request only.
        assert!(st.admin_worker.run(|_| -> u8 { panic!("a bad job") }).await.is_none());
        assert_eq!(st.admin_worker.run(|_| 7).await, Some(7));
    }

    #[tokio::test]
    async fn the_current_studys_pages_are_ready_before_the_first_participant() {
        let dir = tempfile::tempdir().unwrap();
        let st = AppState::new(Store::open(&dir.path().join("s.db")).unwrap(), "t").unwrap();
        let mut keys: Vec<String> =
            st.pages.lock().unwrap().keys().map(|(_, l, c)| format!("{l}{c:?}")).collect();
        keys.sort();
        assert_eq!(keys, ["ENone", "NNone", "ONone", "SNone"]);
        // The page a participant gets is the cached one.
        let (_, Json(p)) = create_participant(State(st.clone())).await.map_err(|e| e.1).unwrap();
        let id = p["id"].as_str().unwrap().to_string();
        let res = present(State(st.clone()), UrlPath(id), Bytes::from(r#"{"position":0}"#))
            .await
            .map_err(|e| e.1)
            .unwrap();
        let body = axum::body::to_bytes(res.into_body(), usize::MAX).await.unwrap();
        let page: serde_json::Value = serde_json::from_slice(&body).unwrap();
        let letter = p["sequence"].as_str().unwrap()[..1].to_string();
        let cached = st.pages.lock().unwrap()[&(1, letter.clone(), None)].clone();
        let want: serde_json::Value = serde_json::from_str(&format!("{{{cached}}}")).unwrap();
        assert_eq!((page["letter"].as_str(), &page["stimulus"]), (Some(letter.as_str()), &want["stimulus"]));
        assert_eq!(st.pages.lock().unwrap().len(), 4, "nothing compiled again");
    }

    fn bearer(token: &str) -> HeaderMap {
        let mut headers = HeaderMap::new();
        headers.insert(header::AUTHORIZATION, HeaderValue::from_str(&format!("Bearer {token}")).unwrap());
        headers
    }

    #[test]
    fn listen_addresses_take_an_optional_tcp_prefix() {
        assert_eq!(parse_listen("tcp:0.0.0.0:8080").unwrap(), "0.0.0.0:8080".parse().unwrap());
        assert_eq!(parse_listen("127.0.0.1:1").unwrap().port(), 1);
        let err = parse_listen("bad").unwrap_err();
        assert!(err.is_bad_input());
        assert_eq!(err.to_string(), "--listen: \"bad\" is not HOST:PORT (or tcp:HOST:PORT)");
    }
}
